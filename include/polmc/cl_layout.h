/* The OpenCL engine's buffer layouts, which the host
 * (host/engines/opencl/) and the kernel (kernels/) both
 * compile: the 128-bit accumulator slots of a detector lane, the rows of
 * the detector table and the fields of a collision record.  Usable
 * unchanged from C11 and OpenCL C.
 *
 * Accumulator slots.  Per detector lane: POLMC_D_NCHAN sums, POLMC_D_NCHAN
 * squares, the squared difference (x_tot_pol − x_tot_sca)² (the squared
 * slots' fine ranges), then the coarse ranges of those POLMC_D_NCHAN + 1
 * squared slots, slot s's at s + POLMC_SQ_COARSE (the kernel's acc_sq).
 * Detector chunk c's slot s of lane l is 128-bit word (c·POLMC_DSLOTS + s)·VW
 * + l; after every chunk come the POLMC_FG_NCHAN face/global sums
 * (polmc/channels.h) and their POLMC_FG_NCHAN squares.
 */
#ifndef POLMC_CL_LAYOUT_H
#define POLMC_CL_LAYOUT_H

#include "polmc/channels.h"
#include "polmc/static_check.h"

#define POLMC_SLOT_SQ(c) (POLMC_D_NCHAN + (c))   /* the square of channel c */
#define POLMC_SLOT_CROSS (2 * POLMC_D_NCHAN)      /* (x_tot_pol − x_tot_sca)² */
#define POLMC_SQ_COARSE (POLMC_D_NCHAN + 1)
#define POLMC_DSLOTS (3 * POLMC_D_NCHAN + 2)

POLMC_STATIC_CHECK(POLMC_SLOT_CROSS + 1 == POLMC_SQ_COARSE + POLMC_D_NCHAN &&
                       POLMC_SQ_COARSE + POLMC_SLOT_CROSS + 1 == POLMC_DSLOTS,
                   slots_coarse_after_fine);

/* The detector table: row q of lane l (all chunks' lanes in a row) holds
 * the position (3 rows), the normal (3), the near regions' mean kernels
 * Ω_f/A_f per face (−1 where empty; host/physics/near_wall.h), the
 * polarization frame's reference axis (3; METHOD §5.1) and the high-score
 * tail's threshold τ (NaN where the lane counts nothing; polmc/tail_bins.h)
 * and the source of a per-source copy (−1 for the others). */
enum polmc_det_row {
    POLMC_DET_POS = 0,
    POLMC_DET_NORMAL = 3,
    POLMC_DET_NEAR = 6,
    POLMC_DET_REF = POLMC_DET_NEAR + POLMC_NFACES,
    POLMC_DET_TAU = POLMC_DET_REF + 3,
    POLMC_DET_SRC,   /* "per_source": the source whose histories the lane scores, −1: all */
    POLMC_DET_ROWS
};
POLMC_STATIC_CHECK(POLMC_DET_NORMAL == POLMC_DET_POS + 3 && POLMC_DET_NEAR == POLMC_DET_NORMAL + 3,
                   detector_rows);

/* A collision record: the scoring event's point p (3 reals), the emitter
 * factors of the polarized and the scalar weight, the face (as a real). */
enum polmc_rec_field {
    POLMC_REC_P = 0,
    POLMC_REC_FP = 3,
    POLMC_REC_FS,
    POLMC_REC_FACE,
    POLMC_REC_FIELDS
};
POLMC_STATIC_CHECK(POLMC_REC_FP == POLMC_REC_P + 3, record_point);

#endif
