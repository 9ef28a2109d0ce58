"""The C library and its public API (include/polmc/polmc.h) as ctypes
declarations.  Every struct here mirrors the header field for field; the
header appends fields only, and polmc_api_version() is checked on load."""

import ctypes
import ctypes.util
import os
from ctypes import (CFUNCTYPE, POINTER, Structure, c_char, c_char_p, c_double, c_int,
                    c_size_t, c_uint64, c_void_p)

API_VERSION = 1
ERROR_MAX = 1024

# enum polmc_status
OK, ERR_RUN, ERR_INPUT, ERR_DEVICE = 0, 1, 2, 3


class Error(Structure):
    _fields_ = [("code", c_int), ("message", c_char * ERROR_MAX)]


class Value(Structure):
    _fields_ = [("value", c_double), ("se", c_double)]


class Progress(Structure):
    _fields_ = [("histories", c_uint64), ("photons", c_uint64), ("seconds", c_double),
                ("time_limit", c_double), ("rate", c_double), ("worst_rse", c_double),
                ("target_rse", c_double), ("worst_delta_se", c_double),
                ("target_delta_se", c_double), ("eta", c_double), ("checks_failing", c_int),
                ("final", c_int)]


PROGRESS_FN = CFUNCTYPE(None, c_void_p, POINTER(Progress))
MESSAGE_FN = CFUNCTYPE(None, c_void_p, c_char_p)


class RunOptions(Structure):
    _fields_ = [("engine", c_char_p), ("device", c_char_p), ("generic", c_int),
                ("precision", c_char_p), ("photons", c_uint64), ("seed", c_uint64),
                ("target_rse", c_double), ("target_delta_se", c_double),
                ("time_limit", c_double), ("checkpoint", c_char_p), ("resume", c_char_p),
                ("checkpoint_every", c_double), ("convergence", c_void_p),
                ("cancel", POINTER(c_int)),   # volatile sig_atomic_t * (an int on Linux)
                ("progress", PROGRESS_FN), ("progress_ctx", c_void_p),
                ("message", MESSAGE_FN), ("message_ctx", c_void_p), ("mpi", c_int),
                ("engine_options", POINTER(c_char_p)), ("n_engine_options", c_size_t)]


class RunSummary(Structure):
    _fields_ = [("engine", c_char_p), ("device", c_char_p), ("precision", c_char_p),
                ("kernel", c_char_p), ("scene_hash", c_char_p), ("photons", c_uint64),
                ("seed", c_uint64), ("seconds", c_double), ("setup_seconds", c_double),
                ("partial", c_int), ("stop_reason", c_char_p),
                ("truncated_histories", c_uint64), ("events_per_history", Value),
                ("flux", c_double), ("absorbed_total", Value), ("absorbed_total_sca", Value),
                ("absorbed_obstacles", Value), ("absorbed_obstacles_sca", Value),
                ("detectors", c_int), ("grids", c_int), ("faces", c_int),
                ("checks_failed", c_int), ("batches", c_int)]


# the estimates of a detector, in the header's order
DETECTOR_VALUES = ["E_pol", "E_sca", "delta", "E_direct", "E_images", "E_images_sca",
                   "E_diffuse", "E_diffuse_sca", "S_Q", "S_U", "S_V", "dop", "aop_deg"]


class DetectorValues(Structure):
    _fields_ = ([("name", c_char_p), ("position", c_double * 3), ("normal", c_double * 3),
                 ("reference", c_double * 3)] + [(k, Value) for k in DETECTOR_VALUES] +
                [("E_pol_batch_se", c_double), ("E_sca_batch_se", c_double),
                 ("delta_batch_se", c_double), ("checks_passed", c_int), ("grid", c_int)])


class FaceValues(Structure):
    _fields_ = [("name", c_char_p), ("E_avg_pol", Value), ("E_avg_sca", Value),
                ("absorbed_pol", Value), ("absorbed_sca", Value)]


GRID_VALUES = ["E_avg_pol", "E_avg_sca", "delta_avg", "u0_pol", "u1_pol", "E_min_pol",
               "E_max_pol"]


class GridValues(Structure):
    _fields_ = ([("name", c_char_p), ("axis", c_int), ("u_axis", c_int), ("v_axis", c_int),
                 ("offset", c_double), ("nu", c_int), ("nv", c_int), ("u", POINTER(c_double)),
                 ("v", POINTER(c_double)), ("first_detector", c_int)] +
                [(k, Value) for k in GRID_VALUES])


class CheckOptions(Structure):
    _fields_ = [("photons", c_uint64), ("seed", c_uint64), ("tolerance", c_double),
                ("device", c_char_p), ("generic", c_int), ("precision", c_char_p),
                ("engine_options", POINTER(c_char_p)), ("n_engine_options", c_size_t),
                ("test_plant_sq", c_double), ("message", MESSAGE_FN), ("message_ctx", c_void_p)]


CHECK_FIELDS = ["E_pol_reference", "E_pol_opencl", "E_pol", "E_sca", "direct", "images_pol",
                "images_sca", "diffuse_pol", "diffuse_sca", "image_order_K", "delta", "delta_se",
                "stokes"]


class CheckDetector(Structure):
    _fields_ = [("name", c_char_p)] + [(k, c_double) for k in CHECK_FIELDS] + [("agree", c_int)]


def _find():
    env = os.environ.get("POLMC_LIBRARY")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    for name in sorted(os.listdir(here)):
        if name.startswith("libpolmc.so") or name in ("libpolmc.dylib", "polmc.dll"):
            return os.path.join(here, name)
    found = ctypes.util.find_library("polmc")
    if found:
        return found
    raise ImportError("polmc: libpolmc is not installed with this package (pip install ./python "
                      "builds it) and POLMC_LIBRARY does not name it")


def _declare(lib):
    P = c_void_p
    sigs = {
        "polmc_version": (c_char_p, []),
        "polmc_api_version": (c_int, []),
        "polmc_free": (None, [c_void_p]),
        "polmc_scene_doc_builtin": (P, [POINTER(Error)]),
        "polmc_scene_doc_parse": (P, [c_char_p, c_size_t, c_char_p, POINTER(Error)]),
        "polmc_scene_doc_read": (P, [c_char_p, POINTER(Error)]),
        "polmc_scene_doc_copy": (P, [P, POINTER(Error)]),
        "polmc_scene_doc_free": (None, [P]),
        "polmc_scene_doc_set": (c_int, [P, c_char_p, POINTER(Error)]),
        "polmc_scene_doc_check": (c_int, [P, POINTER(Error)]),
        "polmc_scene_doc_json": (c_void_p, [P, c_int, POINTER(Error)]),
        "polmc_scene_doc_warnings": (c_int, [P, MESSAGE_FN, c_void_p]),
        "polmc_scene_doc_detector_count": (c_int, [P]),
        "polmc_scene_doc_grid_count": (c_int, [P]),
        "polmc_run_options_init": (None, [POINTER(RunOptions)]),
        "polmc_run_scene": (P, [P, POINTER(RunOptions), POINTER(Error)]),
        "polmc_result_summary": (POINTER(RunSummary), [P]),
        "polmc_result_detector": (POINTER(DetectorValues), [P, c_int]),
        "polmc_result_face": (POINTER(FaceValues), [P, c_int]),
        "polmc_result_grid": (POINTER(GridValues), [P, c_int]),
        "polmc_result_json": (c_void_p, [P]),
        "polmc_result_csv": (c_void_p, [P]),
        "polmc_result_table": (c_void_p, [P, c_int]),
        "polmc_result_warnings": (c_int, [P, MESSAGE_FN, c_void_p]),
        "polmc_result_free": (None, [P]),
        "polmc_check_options_init": (None, [POINTER(CheckOptions)]),
        "polmc_check_scene": (P, [P, POINTER(CheckOptions), POINTER(Error)]),
        "polmc_check_agree": (c_int, [P]),
        "polmc_check_detector_count": (c_int, [P]),
        "polmc_check_detector_at": (POINTER(CheckDetector), [P, c_int]),
        "polmc_check_text": (c_char_p, [P]),
        "polmc_check_report_free": (None, [P]),
    }
    for name, (res, args) in sigs.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args


def load():
    lib = ctypes.CDLL(_find())   # CDLL: every call releases the GIL
    _declare(lib)
    if lib.polmc_api_version() != API_VERSION:
        raise ImportError("polmc: libpolmc has API version %d, this package wants %d"
                          % (lib.polmc_api_version(), API_VERSION))
    return lib


def take_string(lib, ptr):
    """The library's malloc'd char * as a str, freed."""
    if not ptr:
        return None
    try:
        return ctypes.string_at(ptr).decode("utf-8")
    finally:
        lib.polmc_free(ptr)
