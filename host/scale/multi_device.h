/* Several OpenCL devices in one process (--device all, --device 0,1): one
 * engine and one thread per device.  Every batch of histories is cut into
 * consecutive ranges in proportion to each device's measured throughput;
 * afterwards the other devices' exact states are added into the first
 * device's (host/engines/xengine.h), so the tallies are bitwise those of one device
 * running every history, whatever the split, provided the devices compute
 * alike (devices of one kind and driver; docs/USER_GUIDE.md "Several devices in one process"). */
#ifndef POLMC_MULTI_DEVICE_H
#define POLMC_MULTI_DEVICE_H

#include <stddef.h>
#include "engines/opencl/engine_opencl.h"
#include "engines/xengine.h"

typedef struct polmc_multi polmc_multi;

/* 1 when --device's value names several devices: "all" or a comma list. */
int polmc_multi_requested(const char *device);

/* Engines for the devices of `list` ("all", or indices and name substrings
 * separated by commas), each with the options o (o->device is ignored).
 * NULL with a one-line message naming --device when a device cannot be used
 * or the list is malformed; *input is then 1 for a bad list, 0 otherwise. */
polmc_multi *polmc_multi_create(const polmc_scene *s, const polmc_cl_options *o, const char *list,
                                int *input, char *err, size_t errlen);
void polmc_multi_free(polmc_multi *m);
polmc_xengine polmc_multi_engine(polmc_multi *m);
/* "NAME (K devices)", and the devices' kind ("mixed" if they differ). */
const char *polmc_multi_device_name(const polmc_multi *m);
const char *polmc_multi_device_kind(const polmc_multi *m);

#endif
