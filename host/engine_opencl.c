/* The OpenCL engine (placeholder so that polmc links; the real engine follows). */
#include <stdlib.h>
#include "engine_opencl.h"

int polmc_cl_list_devices(FILE *out)
{
    fprintf(out, "OpenCL engine not built yet\n");
    return 0;
}

int polmc_cl_available(void) { return 0; }

polmc_cl *polmc_cl_create(const polmc_scene *s, const polmc_cl_options *o, char *err, size_t errlen)
{
    (void)s;
    (void)o;
    snprintf(err, errlen, "OpenCL engine not implemented yet (use --engine reference)");
    return NULL;
}

int polmc_cl_run(polmc_cl *e, uint64_t seed, uint64_t first, uint64_t count, polmc_tally *t,
                 char *err, size_t errlen)
{
    (void)e, (void)seed, (void)first, (void)count, (void)t;
    snprintf(err, errlen, "OpenCL engine not implemented yet");
    return -1;
}

const char *polmc_cl_device_name(const polmc_cl *e)
{
    (void)e;
    return "none";
}

void polmc_cl_free(polmc_cl *e) { (void)e; }
