/* `polmc check`: the OpenCL engine against the reference on the same seed and
 * histories, history by history (see cmd_check.c). */
#ifndef POLMC_CMD_CHECK_H
#define POLMC_CMD_CHECK_H

/* argv[0] is "check".  Exit status: 0 the engines agree, 1 they disagree or
 * a run failed, 2 bad input, 3 no usable OpenCL device. */
int polmc_cmd_check(int argc, char **argv);

#endif
