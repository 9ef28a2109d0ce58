/* The one clock: seconds on CLOCK_MONOTONIC (never jumps with the wall
 * clock), for time limits, checkpoint intervals and the reported times. */
#ifndef POLMC_CLOCK_H
#define POLMC_CLOCK_H

double polmc_now(void);

#endif
