"""polmc: polarization in the light of a room, by Monte Carlo.

The Python face of libpolmc (its public C API, include/polmc/polmc.h): the
same scenes, the same engines, the same numbers as the ``polmc`` command.

    >>> import polmc
    >>> scene = polmc.Scene.default()                      # the paper's room
    >>> scene.set("materials.paper.specular_fraction", 0.3)
    >>> r = polmc.run(scene, photons=100000, seed=1)
    >>> r.detectors.E_pol, r.detectors.E_pol_se, r.detectors.delta
    >>> r.grids["workplane"].E_pol        # a 2-D array, rows along the plane's v axis

Units: lengths in the scene's unit (metres in the examples), E in flux per
area (lm and m give lx), Δ as a fraction, angles in degrees.  Every
estimate comes with its standard error (``*_se``; NaN where none can be
estimated).
"""

import ctypes
import json
import math
import os
import threading
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _lib

__all__ = ["Scene", "Result", "Detectors", "Faces", "Grid", "CheckReport", "run", "check", "PolmcError",
           "SceneError", "OptionError", "DeviceError", "RunError", "version"]

_L = _lib.load()


def version() -> str:
    """The version of libpolmc behind this package."""
    return _L.polmc_version().decode()


class PolmcError(Exception):
    """A failure of libpolmc; ``message`` is the line the ``polmc`` command prints
    after "polmc: "."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


class SceneError(PolmcError, ValueError):
    """Bad scene input; ``path`` is the dotted path of the field the message
    names ("materials.paper.ior"), or the file."""

    def __init__(self, message: str):
        super().__init__(message)
        head = message[len("--set "):] if message.startswith("--set ") else message
        self.path = head.split(":", 1)[0] if ":" in head else ""


class OptionError(PolmcError, ValueError):
    """A bad option of run() or check(); the message names it."""


class DeviceError(PolmcError, RuntimeError):
    """No usable OpenCL device, or the kernel did not build."""


class RunError(PolmcError, RuntimeError):
    """The run failed."""


def _raise(err: "_lib.Error", scene: bool = True):
    msg = err.message.decode("utf-8", "replace")
    if err.code == _lib.ERR_DEVICE:
        raise DeviceError(msg)
    if err.code == _lib.ERR_INPUT:
        raise (SceneError if scene else OptionError)(msg)
    raise RunError(msg)


class Scene:
    """A scene document (docs/SCENE_FORMAT.md) with every default filled in.

    Build one with :meth:`default`, :meth:`from_file` or :meth:`from_dict`;
    edit it with :meth:`set`.  Bad input raises :class:`SceneError` (a
    ``ValueError``) with the ``polmc`` command's message."""

    def __init__(self, _handle):
        self._h = _handle

    def __del__(self):
        h, self._h = getattr(self, "_h", None), None
        if h:
            _L.polmc_scene_doc_free(h)

    @classmethod
    def default(cls) -> "Scene":
        """The built-in scene: the paper's room, a = 0.6, nine floor detectors."""
        err = _lib.Error()
        h = _L.polmc_scene_doc_builtin(ctypes.byref(err))
        if not h:
            _raise(err)
        return cls(h)

    @classmethod
    def from_file(cls, path: Union[str, os.PathLike]) -> "Scene":
        """A scene file (JSON), validated; relative file names in it
        (photometric files) are taken relative to the file's folder."""
        err = _lib.Error()
        h = _L.polmc_scene_doc_read(os.fsencode(path), ctypes.byref(err))
        if not h:
            _raise(err)
        sc = cls(h)
        sc.validate()
        return sc

    @classmethod
    def from_dict(cls, d: Dict[str, Any], name: str = "scene") -> "Scene":
        """A scene from a dict of the JSON scene format, validated."""
        text = json.dumps(d).encode()
        err = _lib.Error()
        h = _L.polmc_scene_doc_parse(text, len(text), name.encode(), ctypes.byref(err))
        if not h:
            _raise(err)
        sc = cls(h)
        sc.validate()
        return sc

    def copy(self) -> "Scene":
        err = _lib.Error()
        h = _L.polmc_scene_doc_copy(self._h, ctypes.byref(err))
        if not h:
            _raise(err)
        return Scene(h)

    def set(self, path: str, value: Any) -> "Scene":
        """Sets one value by its dotted path, as ``polmc run --set PATH=VALUE``
        ("materials.paper.ior", "detectors.0.position.2"); ``value`` is any
        JSON value (None removes the key).  Returns the scene."""
        err = _lib.Error()
        assignment = "%s=%s" % (path, json.dumps(value))
        if _L.polmc_scene_doc_set(self._h, assignment.encode(), ctypes.byref(err)):
            _raise(err)
        return self

    def validate(self) -> None:
        """Checks every key strictly; raises SceneError with the first problem."""
        err = _lib.Error()
        if _L.polmc_scene_doc_check(self._h, ctypes.byref(err)):
            _raise(err)

    def to_dict(self) -> Dict[str, Any]:
        """The effective scene (what ``polmc scene`` prints) as a dict."""
        return json.loads(self.to_json(pretty=False))

    def to_json(self, pretty: bool = True) -> str:
        err = _lib.Error()
        s = _lib.take_string(_L, _L.polmc_scene_doc_json(self._h, int(pretty), ctypes.byref(err)))
        if s is None:
            _raise(err)
        return s

    def warnings(self) -> List[str]:
        """The scene's warnings, one line each, as the command prints them."""
        lines: List[str] = []
        fn = _lib.MESSAGE_FN(lambda ctx, line: lines.append(line.decode()))
        _L.polmc_scene_doc_warnings(self._h, fn, None)
        return lines


_VALUE_FIELDS = _lib.DETECTOR_VALUES


class Detectors:
    """Every detector's estimates as NumPy arrays of shape (n,): for each
    estimate X of E_pol, E_sca, delta, E_direct, E_images, E_images_sca,
    E_diffuse, E_diffuse_sca, S_Q, S_U, S_V, dop, aop_deg the array ``X`` and
    its standard errors ``X_se``; ``names``, ``position``, ``normal`` and
    ``reference`` (n, 3); ``checks_passed`` (1 passed, 0 failed, -1 not
    judged); ``grid`` (the grid index, -1 none)."""

    def __init__(self, rows):
        n = len(rows)
        self.names = [r.name.decode() for r in rows]
        for k in ("position", "normal", "reference"):
            setattr(self, k, np.array([list(getattr(r, k)) for r in rows], dtype=float).reshape(n, 3))
        for k in _VALUE_FIELDS:
            setattr(self, k, np.array([getattr(r, k).value for r in rows], dtype=float))
            setattr(self, k + "_se", np.array([getattr(r, k).se for r in rows], dtype=float))
        for k in ("E_pol_batch_se", "E_sca_batch_se", "delta_batch_se"):
            setattr(self, k, np.array([getattr(r, k) for r in rows], dtype=float))
        self.checks_passed = np.array([r.checks_passed for r in rows], dtype=int)
        self.grid = np.array([r.grid for r in rows], dtype=int)

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)


class Grid:
    """One calculation grid: its points' estimates as 2-D arrays of shape
    (nv, nu) in the plane's own axes — row j along ``v`` (the plane's second
    axis in x, y, z order), column i along ``u`` — so that ``E_pol[j, i]`` is
    the point NAME[i,j] at (u[i], v[j]); ``u_axis``, ``v_axis`` and ``axis``
    are 0, 1, 2 for x, y, z and ``offset`` the plane's coordinate.  Every
    detector array (E_pol, E_pol_se, delta, ...) is there, and the summary
    values E_avg, U0, ... with their SEs."""

    def __init__(self, g, det: Detectors):
        self.name = g.name.decode()
        self.axis, self.u_axis, self.v_axis, self.offset = g.axis, g.u_axis, g.v_axis, g.offset
        self.u = np.array([g.u[i] for i in range(g.nu)], dtype=float)
        self.v = np.array([g.v[j] for j in range(g.nv)], dtype=float)
        first, nu, nv = g.first_detector, g.nu, g.nv
        sl = slice(first, first + nu * nv)
        for k in _VALUE_FIELDS:
            for suffix in ("", "_se"):
                setattr(self, k + suffix, getattr(det, k + suffix)[sl].reshape(nv, nu))
        self.checks_passed = det.checks_passed[sl].reshape(nv, nu)
        names = {"E_avg_pol": "E_avg", "E_avg_sca": "E_avg_sca", "delta_avg": "delta_avg",
                 "u0_pol": "U0", "u1_pol": "U1", "E_min_pol": "E_min", "E_max_pol": "E_max"}
        for k, mine in names.items():
            val = getattr(g, k)
            setattr(self, mine, val.value)
            setattr(self, mine + "_se", val.se)

    @property
    def shape(self):
        return self.E_pol.shape


class Faces:
    """The room's six faces as arrays of shape (6,): ``names`` ("wall_x0", ...,
    "floor", "ceiling"), their average irradiance ``E_avg_pol``,
    ``E_avg_sca`` and absorbed flux ``absorbed_pol``, ``absorbed_sca``, each
    with ``*_se``."""

    def __init__(self, rows):
        self.names = [r.name.decode() for r in rows]
        for k in ("E_avg_pol", "E_avg_sca", "absorbed_pol", "absorbed_sca"):
            setattr(self, k, np.array([getattr(r, k).value for r in rows], dtype=float))
            setattr(self, k + "_se", np.array([getattr(r, k).se for r in rows], dtype=float))

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)


class Result:
    """What a run gives: ``summary`` (a dict: engine, device, precision,
    kernel, scene_hash, photons, seed, seconds, partial, stop_reason, ...),
    ``detectors`` (:class:`Detectors`), ``faces`` (:class:`Faces`), ``grids`` (name →
    :class:`Grid`), ``partial`` (True when stopped early, by Ctrl-C or a
    limit before the count) and :meth:`to_json`, the document of
    ``polmc run --json``."""

    def __init__(self, handle):
        self._h = handle
        s = _L.polmc_result_summary(handle).contents
        self.summary: Dict[str, Any] = {}
        for name, _t in _lib.RunSummary._fields_:
            v = getattr(s, name)
            if isinstance(v, bytes):
                v = v.decode()
            elif isinstance(v, _lib.Value):
                v = (v.value, v.se)
            self.summary[name] = v
        self.partial = bool(s.partial)
        rows = [_L.polmc_result_detector(handle, i).contents for i in range(s.detectors)]
        self.detectors = Detectors(rows)
        self.faces = Faces([_L.polmc_result_face(handle, i).contents for i in range(s.faces)])
        self.grids: Dict[str, Grid] = {}
        for i in range(s.grids):
            g = Grid(_L.polmc_result_grid(handle, i).contents, self.detectors)
            self.grids[g.name] = g

    def __del__(self):
        h, self._h = getattr(self, "_h", None), None
        if h:
            _L.polmc_result_free(h)

    def to_json(self) -> str:
        """The JSON document ``polmc run --json`` writes, as text."""
        return _lib.take_string(_L, _L.polmc_result_json(self._h))

    def to_csv(self) -> str:
        return _lib.take_string(_L, _L.polmc_result_csv(self._h))

    def table(self, components: bool = False) -> str:
        """The table ``polmc run`` prints."""
        return _lib.take_string(_L, _L.polmc_result_table(self._h, int(components)))

    def warnings(self) -> List[str]:
        lines: List[str] = []
        fn = _lib.MESSAGE_FN(lambda ctx, line: lines.append(line.decode()))
        _L.polmc_result_warnings(self._h, fn, None)
        return lines


# The options' checks say what the command's say of its --options (with the
# option's name as the keyword argument's).

def _is_int(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, np.integer))


def _photons(v, hi: int = 10 ** 14) -> int:
    if not _is_int(v) or not 1 <= int(v) <= hi:
        raise OptionError("photons: '%s' must be a whole number of histories from 1 to %s "
                          "(for longer runs: target_rse or time_limit)"
                          % (v, "1e14" if hi == 10 ** 14 else "%g" % hi))
    return int(v)


def _seed(v) -> int:
    if not _is_int(v) or not 0 <= int(v) <= 2 ** 64 - 1:
        raise OptionError("seed: '%s' is not a non-negative integer (at most 18446744073709551615)" % v)
    return int(v)


def _rule(name: str, v) -> float:
    if v is None:
        return 0.0
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or \
            not (v > 0 and math.isfinite(v)):
        raise OptionError("%s: '%s' must be a positive number" % (name, v))
    return float(v)


def _progress_bar(enabled: bool):
    if not enabled:
        return None
    try:
        import tqdm  # type: ignore
    except ImportError:
        return None
    return tqdm.tqdm(unit="hist", unit_scale=True, leave=False)


def run(scene: Scene, photons: Optional[int] = None, engine: str = "opencl", seed: int = 1,
        target_rse: Optional[float] = None, target_delta_se: Optional[float] = None,
        time_limit: Optional[float] = None, device: Optional[Union[str, int]] = None,
        precision: Optional[str] = None, progress: bool = True, generic: bool = False,
        messages: Optional[List[str]] = None) -> Result:
    """Traces ``scene`` and returns a :class:`Result`.

    photons: histories (default 100000, or no limit when a stopping rule is
    given); engine: "opencl" or "reference"; seed: the random stream;
    target_rse / target_delta_se: stop when every detector's relative SE of
    E / SE of Δ is at most this (and the statistical checks pass);
    time_limit: seconds of wall time, the kernel build included; device: an
    OpenCL device index or name (substring); precision: "float" or "double"
    (OpenCL); progress: a tqdm bar when tqdm is installed; messages: a list
    that receives the warnings and notes.

    The GIL is released while the run traces, so other threads go on.
    Ctrl-C (KeyboardInterrupt) stops the run after the batch in flight and
    returns the partial result, ``result.partial`` True.  Bad options raise
    :class:`OptionError`, bad scenes :class:`SceneError` (both ValueError),
    no device :class:`DeviceError`."""
    if not isinstance(scene, Scene):
        raise OptionError("scene: must be a polmc.Scene (got %s)" % type(scene).__name__)
    o = _lib.RunOptions()
    _L.polmc_run_options_init(ctypes.byref(o))
    keep = []   # what the options point to, alive until the run ends

    def cstr(x):
        b = str(x).encode()
        keep.append(b)
        return b

    if engine is not None:
        o.engine = cstr(engine)
    if device is not None:
        o.device = cstr(device)
    if precision is not None:
        o.precision = cstr(precision)
    o.generic = int(bool(generic))
    if photons is not None:
        o.photons = _photons(photons)
    o.seed = _seed(seed)
    o.target_rse = _rule("target_rse", target_rse)
    o.target_delta_se = _rule("target_delta_se", target_delta_se)
    o.time_limit = _rule("time_limit", time_limit)
    cancel = ctypes.c_int(0)
    o.cancel = ctypes.pointer(cancel)
    bar = _progress_bar(progress)

    def on_progress(ctx, p):
        if bar is not None:
            pr = p.contents
            if pr.photons and bar.total is None:
                bar.total = pr.photons
            bar.n = pr.histories
            bar.refresh()

    def on_message(ctx, line):
        if messages is not None:
            messages.append(line.decode())

    pfn, mfn = _lib.PROGRESS_FN(on_progress), _lib.MESSAGE_FN(on_message)
    o.progress, o.message = pfn, mfn
    err = _lib.Error()
    out: Dict[str, Any] = {}

    done = threading.Event()

    def work():
        try:
            out["h"] = _L.polmc_run_scene(scene._h, ctypes.byref(o), ctypes.byref(err))
        finally:
            done.set()

    # The run traces in a thread of its own (the GIL released in the call),
    # so that this one can take Ctrl-C.  Waited for on an Event, not by
    # Thread.join: a join interrupted by KeyboardInterrupt can leave the
    # thread marked as finished while it runs on.
    threading.Thread(target=work, name="polmc-run", daemon=True).start()
    try:
        while not done.wait(0.05):
            pass
    except KeyboardInterrupt:
        cancel.value = 1   # the library's cancellation flag: it stops after the batch in flight
        while True:
            try:
                if done.wait(0.05):
                    break
            except KeyboardInterrupt:
                pass   # already stopping
    finally:
        if bar is not None:
            bar.close()
    if not out.get("h"):
        _raise(err, scene=err.message.decode("utf-8", "replace").split(":", 1)[0]
               not in ("engine", "precision", "photons", "target_rse", "target_delta_se",
                       "time_limit", "device", "seed"))
    return Result(out["h"])


class CheckReport:
    """The engines' cross-check (``polmc check``): ``agree``, ``text`` (the
    report as the command prints it) and ``detectors``, a list of dicts of
    the relative differences."""

    def __init__(self, handle):
        try:
            self.agree = bool(_L.polmc_check_agree(handle))
            self.text = _L.polmc_check_text(handle).decode()
            self.detectors = []
            for i in range(_L.polmc_check_detector_count(handle)):
                d = _L.polmc_check_detector_at(handle, i).contents
                row = {k: getattr(d, k) for k in _lib.CHECK_FIELDS}
                row["name"], row["agree"] = d.name.decode(), bool(d.agree)
                self.detectors.append(row)
        finally:
            _L.polmc_check_report_free(handle)


def check(scene: Scene, photons: int = 10000, seed: int = 1, tolerance: float = 1e-4,
          device: Optional[Union[str, int]] = None, precision: Optional[str] = None,
          generic: bool = False) -> CheckReport:
    """The reference engine and the OpenCL engine trace the same histories,
    and every detector's estimates are compared (``polmc check``)."""
    o = _lib.CheckOptions()
    _L.polmc_check_options_init(ctypes.byref(o))
    o.photons = _photons(photons, 10 ** 8)
    o.seed = _seed(seed)
    o.tolerance = _rule("tolerance", tolerance)
    keep = []
    if device is not None:
        keep.append(str(device).encode())
        o.device = keep[-1]
    if precision is not None:
        keep.append(str(precision).encode())
        o.precision = keep[-1]
    o.generic = int(bool(generic))
    err = _lib.Error()
    h = _L.polmc_check_scene(scene._h, ctypes.byref(o), ctypes.byref(err))
    if not h:
        _raise(err)
    return CheckReport(h)
