/* `polmc check` (placeholder: the real cross-check follows). */
#include <stdio.h>
#include "cmd_check.h"

int polmc_cmd_check(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "polmc: check: not implemented yet\n");
    return 3;
}
