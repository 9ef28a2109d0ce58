/* The tally channels (METHOD §5, §6, §8): per detector, per face and of the
 * whole history, as numbers that the tally (polmc/tally.h), both engines and
 * the kernel share, usable unchanged from C11 and OpenCL C.
 *
 * A tally holds, for ndet detectors, the detector channels of each, then the
 * face channels of each face, then the global channels (polmc_chan_* in
 * polmc/tally.h).  The part after the detectors, face f's channel c at
 * POLMC_FG_FACE(f, c) and global channel c at POLMC_FG_GLOBAL(c), is the
 * face/global block that a history fills on its own (the kernel's fg[]).
 */
#ifndef POLMC_CHANNELS_H
#define POLMC_CHANNELS_H

#include "polmc/faces.h"
#include "polmc/static_check.h"

/* Channels per detector.  TOT_* are the per-history totals, tallied as
 * channels of their own because their squares are not the sum of the parts'. */
enum polmc_det_channel {
    POLMC_D_DIRECT = 0,   /* n = 0, from the emission point (polarized = scalar) */
    POLMC_D_IMG_POL,      /* specular image chains, polarized weight */
    POLMC_D_IMG_SCA,      /* ... scalar weight */
    POLMC_D_DIF_POL,      /* local estimate at collisions, polarized */
    POLMC_D_DIF_SCA,      /* ... scalar */
    POLMC_D_IMGK_POL,     /* deterministic series: the part of IMG_POL from the chains of
                             the highest order K; stochastic series: the part from the
                             sampled tail, orders > K (docs/USER_GUIDE.md "The image series") */
    POLMC_D_IMGK_SCA,
    POLMC_D_TOT_POL,      /* DIRECT + IMG_POL + DIF_POL */
    POLMC_D_TOT_SCA,      /* DIRECT + IMG_SCA + DIF_SCA */
    /* Q, U, V of the irradiance in the detector's frame (METHOD §5.1), the
     * per-history totals.  Only the image chains carry them (the direct
     * light and every local estimate at a collision are unpolarized), so
     * each is a total and a part at once; the scalar weight has none. */
    POLMC_D_Q,
    POLMC_D_U,
    POLMC_D_V,
    POLMC_D_NCHAN
};

/* Channels per face. */
enum polmc_face_channel {
    POLMC_F_INC_POL = 0,  /* Σ I_in / A_face over the hits: the face-average irradiance */
    POLMC_F_INC_SCA,
    POLMC_F_ABS_POL,      /* expected absorbed weight at the hits */
    POLMC_F_ABS_SCA,
    POLMC_F_NCHAN
};

/* Channels of the whole history. */
enum polmc_global_channel {
    POLMC_G_ABS_POL = 0,  /* total absorbed, polarized: = Φ in expectation */
    POLMC_G_ABS_SCA,
    POLMC_G_ABS_OBST_POL, /* the part of it absorbed by obstacles (METHOD §1) */
    POLMC_G_ABS_OBST_SCA,
    POLMC_G_EVENTS,       /* collisions in the history */
    POLMC_G_NCHAN
};

/* The face/global block. */
#define POLMC_FG_FACE(f, c) ((f) * POLMC_F_NCHAN + (c))
#define POLMC_FG_GLOBAL(c) (POLMC_NFACES * POLMC_F_NCHAN + (c))
#define POLMC_FG_NCHAN POLMC_FG_GLOBAL(POLMC_G_NCHAN)

/* What the kernel's loops over the block assume: each polarized face
 * channel at an even index, its scalar companion after it (the scalar
 * channels are tallied only where a face is specular); EVENTS, an integer
 * count, after every real-valued channel. */
POLMC_STATIC_CHECK(POLMC_F_NCHAN % 2 == 0 && POLMC_F_INC_POL % 2 == 0 && POLMC_F_ABS_POL % 2 == 0 &&
                       POLMC_F_INC_SCA == POLMC_F_INC_POL + 1 && POLMC_F_ABS_SCA == POLMC_F_ABS_POL + 1,
                   face_sca_follows_pol);
POLMC_STATIC_CHECK(POLMC_G_ABS_SCA == POLMC_G_ABS_POL + 1 && POLMC_G_ABS_OBST_POL % 2 == 0 &&
                       POLMC_G_ABS_OBST_SCA == POLMC_G_ABS_OBST_POL + 1 &&
                       POLMC_G_EVENTS == POLMC_G_NCHAN - 1,
                   global_events_last);

#endif
