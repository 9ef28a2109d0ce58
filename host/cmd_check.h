/* `polmc check`: the OpenCL engine against the reference on the same seed and
 * histories, history by history (see cmd_check.c). */
#ifndef POLMC_CMD_CHECK_H
#define POLMC_CMD_CHECK_H

#include <stddef.h>
#include "polmc/scene.h"

/* argv[0] is "check".  Exit status: 0 the engines agree, 1 they disagree or
 * a run failed, 2 bad input, 3 no usable OpenCL device. */
int polmc_cmd_check(int argc, char **argv);

/* 1, with a one-line message in err, when the OpenCL engine cannot run s
 * as asked: the kernel does not draw the stochastic image tail yet (it would
 * trace the truncated series of orders 1..K and the run would call that
 * unbiased).  Without a specular face both series are the same and it runs.
 * Temporary: it goes when the kernel implements the tail. */
int polmc_cl_refuses_scene(const polmc_scene *s, char *err, size_t errlen);

#endif
