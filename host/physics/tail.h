/* The high-score tail of each detector's per-history totals (METHOD §8.4;
 * the bins: include/polmc/tail_bins.h): the thresholds, chosen before the
 * run from the scene alone, and the host's bin of a score. */
#ifndef POLMC_TAIL_H
#define POLMC_TAIL_H

#include "polmc/scene.h"
#include "polmc/tail_bins.h"

/* e[d] = floor(log2(4·Ê_d)) for every detector d, Ê_d the a-priori mean
 * score per history and unit source flux of METHOD §8.4 (the direct part by
 * a fixed quadrature over the source disk, plus the integrating-sphere
 * estimate of the reflected part); POLMC_TAIL_OFF where Ê_d is 0 or not
 * finite, or 2^e[d] is not a normal float (the float kernel must hold τ and
 * every score above it exactly).  A pure function of the scene: every
 * engine, rank, device and resumed session computes the same e. */
void polmc_tail_thresholds(const polmc_scene *s, int *e);

/* The bin of score x (per unit source flux) above τ = 2^e, or −1 when x is
 * below τ (or NaN) or e is POLMC_TAIL_OFF.  The rule of tail_bins.h, in
 * double; the kernel has its own of the float (or double) it computed. */
int polmc_tail_bin(double x, int e);

#endif
