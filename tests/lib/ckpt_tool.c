/* ckpt_tool set-version IN OUT VERSION: a copy of a checkpoint as another
 * polmc version would have written it — the payload's first field (the
 * version string) replaced, length and checksum recomputed — so that the
 * test sees the version check refuse it, not the checksum.  The layout is
 * host/scale/checkpoint.c's: a 32-byte header (magic, format, reserved, payload
 * length, FNV-1a 64 of the payload), then length-prefixed fields. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "stats/exact_sum.h"

static void put64(unsigned char *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (unsigned char)(v >> (8 * i));
}

int main(int argc, char **argv)
{
    if (argc != 5 || strcmp(argv[1], "set-version")) {
        fprintf(stderr, "usage: ckpt_tool set-version IN OUT VERSION\n");
        return 2;
    }
    FILE *f = fopen(argv[2], "rb");
    if (!f) return 2;
    static unsigned char in[1 << 24], out[(1 << 24) + 256];
    size_t n = fread(in, 1, sizeof in, f);
    fclose(f);
    if (n < 36) return 2;
    uint32_t vlen = (uint32_t)in[32] | (uint32_t)in[33] << 8 | (uint32_t)in[34] << 16 |
                    (uint32_t)in[35] << 24;
    if (36 + (size_t)vlen > n) return 2;
    size_t nv = strlen(argv[4]);
    memcpy(out, in, 32);
    out[32] = (unsigned char)nv, out[33] = out[34] = out[35] = 0;
    memcpy(out + 36, argv[4], nv);
    size_t rest = n - 36 - vlen;
    memcpy(out + 36 + nv, in + 36 + vlen, rest);
    size_t total = 36 + nv + rest;
    put64(out + 16, total - 32);
    put64(out + 24, polmc_fnv1a64(POLMC_FNV1A64_INIT, out + 32, total - 32));
    f = fopen(argv[3], "wb");
    if (!f || fwrite(out, 1, total, f) != total || fclose(f) != 0) return 2;
    return 0;
}
