/* polmc: the photon-history kernels (METHOD §4–7).  Entry points:
 *   polmc_trace        one work-item per history follows the photon
 *                      (emission, flights, reflections, roulette), tallies
 *                      the face and global channels and writes one collision
 *                      record per scoring event (score.cl);
 *   polmc_score        work-item (history block, detector chunk) scores the
 *                      records of its histories for its VW detector lanes:
 *                      the direct and local estimates and the image chains,
 *                      then the exact fixed-point sums of x and x² (score.cl);
 *   polmc_histories    the fused path: traces and scores in one pass, for
 *                      scenes of one detector chunk and for the histories
 *                      whose records did not fit (score.cl);
 *   polmc_lanes        the fused path with HW histories as the lanes of a
 *                      vector, for Lambertian rooms of one chunk (lanes.cl);
 *   polmc_lanes_trace  polmc_trace's work with histories as lanes, for
 *                      Lambertian rooms of several chunks (lanes.cl).
 * So the path is traced once, whatever the number of detectors, and scoring
 * runs over records with control flow that is uniform across the lanes.
 * Every path walks a history through the same history() (walk.cl) or its
 * lane-wise twin, and scores an event through the same score_event(): the
 * same events in the same order, so every path gives bitwise the same
 * scores.
 *
 * The kernel mirrors the reference engine (host/engines/reference/engine_reference.c,
 * host/physics/images.c, host/physics/mueller.c) step by step: the same random draws for the
 * same purposes, the same scoring order, the same roulette.  It traces with
 * unit source flux; the host multiplies the tallies by Φ (sums) and Φ²
 * (squares and cross moments).
 *
 * The host prepends a generated prelude of #defines (see program.c,
 * polmc_ocl_build_prelude()):
 *   POLMC_DOUBLE   0/1   arithmetic in float or double (needs cl_khr_fp64)
 *   POLMC_GENERIC  0/1   1: the unspecialised kernel, every scene value read
 *                        from the parameter buffers at run time
 *   VW             4/8/16  detectors per vector (one lane per detector)
 *   HW             histories per vector of the lanes kernels (where built)
 *   DET_SPACE      __constant when the detector table fits the device's
 *                  constant buffer (else __global, the default)
 *   POLMC_REC_SOA  0/1   the records' layout (1 on GPUs: coalesced)
 *   POLMC_WG_REDUCE, POLMC_PIECES, POLMC_GROUPED, POLMC_XLIM_VALUE,
 *   POLMC_SQ_XLIM_VALUE, POLMC_SQ_FINE_LIM   how the sums are formed
 *                  (fixed_point.cl, sums.cl)
 *   P_*, IP_*      layout of the parameter buffers (generic kernel)
 * and, for the specialised kernel (METHOD §9), the scene as constants:
 *   S_NDET, S_NCHUNK, S_HAS_SPEC (some a > 0: Fresnel / polarization code),
 *   S_IMAGES (image chains: some a > 0 and K > 0 or the tail on), S_K,
 *   S_TAIL (the stochastic image tail, include/polmc/image_tail.h),
 *   S_ILO0..2, S_IHI0..2 (the image indices whose chains reflect on
 *   specular faces only), S_CONST_MAT (all faces share one material),
 *   S_METAL (some specular face has a complex index, k > 0: the complex
 *   Fresnel code and V in the image chains; 0 compiles none of it),
 *   S_ABSORBING, room, source, w_min, areas, materials; S_ROOM (the
 *   sources[] or obstacles[] form) with the tables of rooms.cl; S_NEAR (the bounded
 *   local estimate near faces, estimator.near_wall_radius > 0 with some near
 *   region not empty) and S_NEAR_EPS2 (ε²).  The detectors' positions,
 *   normals, near regions, reference axes and tail thresholds are rows of
 *   the buffer DET in both kernels (include/polmc/cl_layout.h).
 * Everything else is common code, so that the specialised and the generic
 * kernels perform the same floating-point operations in the same order and
 * give bitwise identical scores (the specialisation only removes code whose
 * result is known: a·x with a = 0, chains through a = 0, loops over K = 0).
 *
 * The files below, in the order a definition needs them; the build
 * (cmake/embed_kernel.cmake) inlines them here.
 */
#pragma OPENCL FP_CONTRACT OFF
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#if POLMC_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#endif

#include "polmc/rng_layout.h"
#include "polmc/image_tail.h"
#include "polmc/tail_bins.h"
#include "polmc/groups.h"
#include "polmc/cl_layout.h"

#include "real.cl"          /* the arithmetic types, small vector helpers */
#include "scene_access.cl"  /* the scene: constants or parameter buffers */
#include "sampling.cl"      /* random numbers and the directions drawn from them */
#include "optics.cl"        /* Fresnel blocks, Mueller matrices, the specular reflection */
#include "detectors.cl"     /* the detectors as vector lanes, the geometry factor */
#include "rooms.cl"         /* obstacles and luminaires (ROOM) */
#include "rough.cl"         /* rough and polarizing diffuse faces (EXT) */
#include "images.cl"        /* the image chains */
#include "image_tail.cl"    /* the image series: orders 1..K and the sampled tail */
#include "fixed_point.cl"   /* exact 128-bit sums */
#include "walk.cl"          /* one history: the photon's life and its scoring events */
#include "high_tail.cl"     /* the high-score tail's counts */
#include "sums.cl"          /* a work-item's accumulators, groups, flushes */
#include "score.cl"         /* polmc_trace, polmc_score, polmc_histories */
#include "lanes.cl"         /* polmc_lanes, polmc_lanes_trace */
