/* The analog (direct-simulation) estimator of METHOD §5, for validation only.
 *
 * Around every floor detector d (on z = 0, facing +z) lies a horizontal disk
 * of radius r_v.  The analog score of a history is the incoming weight I of
 * each of its floor hits inside the disk, divided by π r_v²: an unbiased
 * estimate of the illuminance averaged over the disk.  It shares nothing with
 * the local estimates of METHOD §5 (no geometry factor, no image chains), so it
 * validates all of them at once, image chains included.
 *
 * The local estimate comparable with it is the same disk average, estimated
 * without bias by the local estimate at a point drawn uniformly in the disk,
 * anew for every history ("jittered" detectors).  The jitter takes its
 * random numbers from blocks of the history's own Philox counter space that
 * the photon never uses (METHOD §7 layout: key (seed_lo, seed_hi), counter
 * (history_lo, history_hi, block, 0)): block POLMC_JITTER_BLOCK + i/2 holds
 * detector i's two uniforms in words 2(i%2), 2(i%2)+1.  Photon blocks are 0
 * (emission) and 1..max_events (collisions), and max_events ≤ 1e9 <
 * POLMC_JITTER_BLOCK, so the photon's stream, and with it every history, is
 * exactly that of an ordinary run.
 *
 * Both estimators run on the reference engine (double, serial).  The two
 * passes are independent when they are given disjoint history ranges.
 */
#ifndef POLMC_ANALOG_H
#define POLMC_ANALOG_H

#include <stddef.h>
#include <stdint.h>
#include "polmc/scene.h"
#include "polmc/tally.h"

#define POLMC_JITTER_BLOCK 0xC0000000u

/* Σx, Σx² and the count of a per-history score. */
typedef struct { double s, ss; uint64_t n; } polmc_acc;

void polmc_acc_add(polmc_acc *a, double x);
/* Mean and standard error sqrt((<x²> − <x>²)/N). */
polmc_estimate polmc_acc_estimate(const polmc_acc *a);

typedef struct {
    double r_v;
    int n;                    /* floor detectors */
    int *idx;                 /* [n] their indices in the scene's detector list */
    polmc_acc *analog_pol, *analog_sca;   /* [n] analog: Σ I_in/(π r_v²) per history */
    polmc_acc *local_pol, *local_sca;     /* [n] local estimate at a jittered point */
    uint64_t analog_truncated, local_truncated;   /* histories capped by max_events */
} polmc_analog;

/* Selects the floor detectors (position z = 0, normal +z) of s, whose disks
 * of radius r_v must lie inside the floor.  0 on success; −1 with a message
 * (no floor detector, r_v not positive, a disk crossing a wall, no memory). */
int polmc_analog_init(polmc_analog *a, const polmc_scene *s, double r_v, char *err, size_t errlen);
void polmc_analog_free(polmc_analog *a);

/* The jitter of detector i (its index among the floor detectors) in history
 * `index`: a point uniform in the disk of radius r_v about the origin. */
void polmc_analog_jitter(uint64_t seed, uint64_t index, int i, double r_v, double out[2]);

/* Analog pass: histories [first, first+count) of stream seed, traced without
 * detectors (only the walk and the disks), into analog_pol/analog_sca. */
int polmc_analog_run_analog(polmc_analog *a, const polmc_scene *s, uint64_t seed, uint64_t first,
                            uint64_t count);

/* Local pass: the same histories' local estimates (direct + image chains +
 * diffuse, METHOD §5) at the jittered detectors, into local_pol/local_sca. */
int polmc_analog_run_local(polmc_analog *a, const polmc_scene *s, uint64_t seed, uint64_t first,
                           uint64_t count);

#endif
