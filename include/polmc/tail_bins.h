/* The high-score tail of each detector's per-history totals (METHOD §8.4):
 * the layout both engines count into, compiled by the host and the kernel.
 *
 * Scores are taken per unit source flux (x/Φ: the kernel's own units), for
 * the per-history totals TOT_POL (row 0) and TOT_SCA (row 1).  Detector d
 * has a threshold τ_d = 2^e_d (e_d chosen by the host before the run from
 * the scene alone, so every engine, rank, device and resumed run uses the
 * same one; POLMC_TAIL_OFF: the detector counts nothing).  A history whose
 * score x ≥ τ_d is counted once in bin
 *     j = POLMC_TAIL_SUB·o + s,   o = floor(log2 x) − e_d,
 *     s = 1 when the significand x/2^floor(log2 x) ≥ 1.5, else 0,
 * clamped to POLMC_TAIL_BINS − 1 (the top bin is open above).  So bin j
 * holds [2^(e_d + j/2)·(1 or 1.5), next edge): two bins per octave, edges
 * exact in binary, the bin a function of the float's exponent and first
 * significand bit only.  Counts are integers: they add exactly, in any
 * order, like the exact sums. */
#ifndef POLMC_TAIL_BINS_H
#define POLMC_TAIL_BINS_H

#define POLMC_TAIL_BINS 64   /* 32 octaves above τ */
#define POLMC_TAIL_SUB 2     /* bins per octave */
#define POLMC_TAIL_ROWS 2    /* TOT_POL, TOT_SCA */
#define POLMC_TAIL_OFF (-100000)

#endif
