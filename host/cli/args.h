/* Option values the subcommands of the command line share. */
#ifndef POLMC_CLI_ARGS_H
#define POLMC_CLI_ARGS_H

#include <stddef.h>
#include <stdint.h>

/* Parses a seed (the value of option opt): the decimal digits of an unsigned
 * 64-bit integer and nothing else — no sign, exponent, fraction or space.
 * Every value is a distinct Philox key (METHOD §7), so one that is not an
 * integer in [0, 2^64) exactly is refused, never rounded.  0 on success, else
 * a one-line message naming opt in err.  (Also used by `polmc run`.) */
int polmc_parse_seed(const char *opt, const char *v, uint64_t *out, char *err, size_t n);

#endif
