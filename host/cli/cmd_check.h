/* `polmc check`: the OpenCL engine against the reference on the same seed and
 * histories, history by history (see cmd_check.c). */
#ifndef POLMC_CMD_CHECK_H
#define POLMC_CMD_CHECK_H

#include <stddef.h>
#include "polmc/scene.h"
#include <stdint.h>

/* argv[0] is "check".  Exit status: 0 the engines agree, 1 they disagree or
 * a run failed, 2 bad input, 3 no usable OpenCL device. */
int polmc_cmd_check(int argc, char **argv);

/* Parses a seed (the value of option opt): the decimal digits of an unsigned
 * 64-bit integer and nothing else — no sign, exponent, fraction or space.
 * Every value is a distinct Philox key (METHOD §7), so one that is not an
 * integer in [0, 2^64) exactly is refused, never rounded.  0 on success, else
 * a one-line message naming opt in err.  (Also used by `polmc run`.) */
int polmc_parse_seed(const char *opt, const char *v, uint64_t *out, char *err, size_t n);

#endif
