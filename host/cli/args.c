/* See args.h. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include "cli/args.h"

int polmc_parse_seed(const char *opt, const char *v, uint64_t *out, char *err, size_t n)
{
    if (!v || !*v) {
        snprintf(err, n, "%s: expects a non-negative integer", opt);
        return -1;
    }
    /* strtoull alone would take "-1" (as 2^64 − 1), " 7" and "+7" */
    for (const char *c = v; *c; c++)
        if (*c < '0' || *c > '9') {
            snprintf(err, n, "%s: '%s' is not a non-negative integer (decimal digits only, at most "
                             "18446744073709551615)", opt, v);
            return -1;
        }
    errno = 0;
    char *end;
    unsigned long long x = strtoull(v, &end, 10);
    if (errno == ERANGE || *end) {
        snprintf(err, n, "%s: '%s' is out of range (at most 18446744073709551615)", opt, v);
        return -1;
    }
    *out = (uint64_t)x;
    return 0;
}
