/* `polmc run --validate-analog R`: the analog estimator of METHOD §5 beside the
 * local estimate averaged over the same floor disks (see analog.h). */
#ifndef POLMC_CMD_ANALOG_H
#define POLMC_CMD_ANALOG_H

/* 1 when argv (the arguments of `run`) asks for the analog validation. */
int polmc_cmd_analog_requested(int argc, char **argv);

/* argv[0] is "run".  Exit codes as polmc's: 0 agreement, 1 some detector
 * differs by more than 4 SE (or the run failed), 2 bad input. */
int polmc_cmd_analog(int argc, char **argv);

#endif
