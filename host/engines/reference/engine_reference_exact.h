/* The reference engine with exact accumulation (METHOD §8.3): the same
 * histories and per-history scores as polmc_reference_run, but Σx, Σx² and
 * the cross moments are kept as exact sums of those doubles
 * (host/stats/exact_sum.h), so the tally does not depend on the order in which
 * histories were added: it is bitwise the same for any split over calls,
 * MPI ranks or interrupted sessions.  The runner uses this one; the plain
 * polmc_reference_run (double sums, history by history) stays for the
 * tests and `polmc check`, which compare single histories.
 *
 * Its cost over the double sums: 67 words and a 6-digit window per
 * accumulator (sum, square and cross moment of every channel; 0.13 MB for
 * the paper's room, 2.9 MB for 256 detectors) and a few integer operations
 * per non-zero score (the time it costs: docs/PERFORMANCE.md, "The cost of
 * features"). */
#ifndef POLMC_ENGINE_REFERENCE_EXACT_H
#define POLMC_ENGINE_REFERENCE_EXACT_H

#include "polmc/scene.h"
#include "engines/xengine.h"

typedef struct polmc_xref polmc_xref;

/* NULL when out of memory; s must outlive it. */
polmc_xref *polmc_xref_create(const polmc_scene *s);
void polmc_xref_free(polmc_xref *r);
polmc_xengine polmc_xref_engine(polmc_xref *r);

#endif
