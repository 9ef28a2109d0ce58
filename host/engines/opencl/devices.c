/* OpenCL platforms and devices: the list `polmc devices` prints, and the
 * device --device picks (an index or a name). */
#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "engines/opencl/cl_internal.h"

/* All devices of all platforms, in platform order; NULL (n = 0) if none. */
static dev_entry *enumerate_devices(int *n, cl_int *why)
{
    *n = 0;
    *why = CL_SUCCESS;
    cl_uint np = 0;
    cl_int rc = clGetPlatformIDs(0, NULL, &np);
    if (rc != CL_SUCCESS || np == 0) {
        *why = rc != CL_SUCCESS ? rc : CL_DEVICE_NOT_FOUND;
        return NULL;
    }
    cl_platform_id *pl = calloc(np, sizeof *pl);
    if (!pl) return NULL;
    if (clGetPlatformIDs(np, pl, NULL) != CL_SUCCESS) {
        free(pl);
        return NULL;
    }
    dev_entry *all = NULL;
    for (cl_uint p = 0; p < np; p++) {
        cl_uint nd = 0;
        if (clGetDeviceIDs(pl[p], CL_DEVICE_TYPE_ALL, 0, NULL, &nd) != CL_SUCCESS || nd == 0) continue;
        cl_device_id *ds = calloc(nd, sizeof *ds);
        dev_entry *grown = ds ? realloc(all, (size_t)(*n + (int)nd) * sizeof *all) : NULL;
        if (!grown) {
            free(ds);
            break;
        }
        all = grown;
        if (clGetDeviceIDs(pl[p], CL_DEVICE_TYPE_ALL, nd, ds, NULL) == CL_SUCCESS)
            for (cl_uint d = 0; d < nd; d++) {
                all[*n].platform = pl[p];
                all[*n].device = ds[d];
                (*n)++;
            }
        free(ds);
    }
    free(pl);
    if (*n == 0) {
        free(all);
        all = NULL;
        *why = CL_DEVICE_NOT_FOUND;
    }
    return all;
}

void polmc_ocl_dev_string(cl_device_id d, cl_device_info what, char *buf, size_t n)
{
    buf[0] = '\0';
    if (clGetDeviceInfo(d, what, n, buf, NULL) != CL_SUCCESS) snprintf(buf, n, "?");
    buf[n - 1] = '\0';
}

int polmc_ocl_has_extension(cl_device_id d, const char *ext)
{
    size_t n = 0;
    if (clGetDeviceInfo(d, CL_DEVICE_EXTENSIONS, 0, NULL, &n) != CL_SUCCESS || n == 0) return 0;
    char *s = malloc(n + 1);
    if (!s) return 0;
    int found = 0;
    if (clGetDeviceInfo(d, CL_DEVICE_EXTENSIONS, n, s, NULL) == CL_SUCCESS) {
        s[n] = '\0';
        size_t k = strlen(ext);
        for (char *p = strstr(s, ext); p; p = strstr(p + 1, ext))
            if ((p == s || p[-1] == ' ') && (p[k] == ' ' || p[k] == '\0')) {
                found = 1;
                break;
            }
    }
    free(s);
    return found;
}

int polmc_cl_list_devices(FILE *out)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    if (!all) {
        fprintf(out, "no OpenCL device found (%s); install an OpenCL driver, e.g. pocl-opencl-icd, "
                     "or use --engine reference\n", polmc_ocl_error_name(why));
        return 0;
    }
    cl_platform_id last = NULL;
    int pidx = -1;
    for (int i = 0; i < n; i++) {
        char name[256], ver[256];
        if (all[i].platform != last) {
            last = all[i].platform;
            pidx++;
            char pname[256], pver[256];
            if (clGetPlatformInfo(last, CL_PLATFORM_NAME, sizeof pname, pname, NULL) != CL_SUCCESS)
                snprintf(pname, sizeof pname, "?");
            if (clGetPlatformInfo(last, CL_PLATFORM_VERSION, sizeof pver, pver, NULL) != CL_SUCCESS)
                snprintf(pver, sizeof pver, "?");
            pname[sizeof pname - 1] = pver[sizeof pver - 1] = '\0';
            fprintf(out, "platform %d: %s (%s)\n", pidx, pname, pver);
        }
        polmc_ocl_dev_string(all[i].device, CL_DEVICE_NAME, name, sizeof name);
        polmc_ocl_dev_string(all[i].device, CL_DEVICE_VERSION, ver, sizeof ver);
        cl_uint cu = 0;
        cl_ulong mem = 0;
        cl_device_type type = 0;
        clGetDeviceInfo(all[i].device, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof cu, &cu, NULL);
        clGetDeviceInfo(all[i].device, CL_DEVICE_GLOBAL_MEM_SIZE, sizeof mem, &mem, NULL);
        clGetDeviceInfo(all[i].device, CL_DEVICE_TYPE, sizeof type, &type, NULL);
        const char *ts = (type & CL_DEVICE_TYPE_GPU) ? "GPU"
                         : (type & CL_DEVICE_TYPE_CPU) ? "CPU"
                         : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator" : "other";
        fprintf(out, "  device %d: %s\n    %s, %s, %u compute units, %.1f GiB; double: %s; "
                     "64-bit atomics: %s\n",
                i, name, ts, ver, (unsigned)cu, (double)mem / 1073741824.0,
                polmc_ocl_has_extension(all[i].device, "cl_khr_fp64") ? "yes" : "no",
                polmc_ocl_has_extension(all[i].device, "cl_khr_int64_base_atomics") ? "yes"
                                                                                      : "no (unusable)");
    }
    free(all);
    return n;
}

int polmc_cl_device_count(void)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    free(all);
    return n;
}

int polmc_cl_available(void)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    free(all);
    return n > 0;
}

static int contains_nocase(const char *hay, const char *needle)
{
    for (const char *p = hay; *p; p++) {
        size_t k = 0;
        while (needle[k] && p[k] && tolower((unsigned char)p[k]) == tolower((unsigned char)needle[k]))
            k++;
        if (!needle[k]) return 1;
    }
    return !*needle;
}

/* Picks a device by index or by a case-insensitive name substring. */
int polmc_ocl_select_device(const char *want, dev_entry *out, char *err, size_t errlen)
{
    int n;
    cl_int why;
    dev_entry *all = enumerate_devices(&n, &why);
    if (!all) {
        polmc_ocl_set_err(err, errlen, "no OpenCL device found (%s); install an OpenCL driver "
                                       "(e.g. pocl-opencl-icd) or use --engine reference",
                          polmc_ocl_error_name(why));
        return -1;
    }
    int pick = -1;
    if (!want || !*want) {
        pick = 0;
    } else {
        char *end;
        long idx = strtol(want, &end, 10);
        if (*end == '\0') {
            if (idx < 0 || idx >= n) {
                polmc_ocl_set_err(err, errlen, "--device %s: no such device index (%d device%s: 0..%d; "
                                               "see polmc devices)", want, n, n == 1 ? "" : "s", n - 1);
                free(all);
                return -1;
            }
            pick = (int)idx;
        } else {
            /* the first device whose name contains it, else the first
             * device of a platform whose name contains it */
            for (int pass = 0; pass < 2 && pick < 0; pass++)
                for (int i = 0; i < n && pick < 0; i++) {
                    char name[256];
                    if (pass == 0) {
                        polmc_ocl_dev_string(all[i].device, CL_DEVICE_NAME, name, sizeof name);
                    } else if (clGetPlatformInfo(all[i].platform, CL_PLATFORM_NAME, sizeof name, name,
                                                 NULL) != CL_SUCCESS) {
                        continue;
                    }
                    name[sizeof name - 1] = '\0';
                    if (contains_nocase(name, want)) pick = i;
                }
            if (pick < 0) {
                polmc_ocl_set_err(err, errlen, "--device '%s': no device or platform name contains it "
                                               "(see polmc devices)", want);
                free(all);
                return -1;
            }
        }
    }
    *out = all[pick];
    free(all);
    return 0;
}
