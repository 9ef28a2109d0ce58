/* The random number layout (METHOD §7): Philox4x32-10 known answers from
 * Random123's kat_vectors, the counter/key layout and the (0,1) mapping. */
#include <stdint.h>
#include "check.h"
#include "polmc/rng_layout.h"

static void kat(uint32_t c0, uint32_t c1, uint32_t c2, uint32_t c3, uint32_t k0, uint32_t k1,
                uint32_t r0, uint32_t r1, uint32_t r2, uint32_t r3)
{
    philox4x32_ctr_t c = { { c0, c1, c2, c3 } };
    philox4x32_key_t k = { { k0, k1 } };
    philox4x32_ctr_t r = philox4x32(c, k);
    CHECK(r.v[0] == r0 && r.v[1] == r1 && r.v[2] == r2 && r.v[3] == r3,
          "philox4x32-10 KAT ctr %08x: got %08x %08x %08x %08x", c0, r.v[0], r.v[1], r.v[2], r.v[3]);
}

int main(void)
{
    /* Random123 examples/kat_vectors, philox4x32 with 10 rounds. */
    kat(0, 0, 0, 0, 0, 0, 0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8);
    kat(0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff,
        0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd);
    kat(0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344, 0xa4093822, 0x299f31d0,
        0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1);

    /* Layout: counter (history_lo, history_hi, block, 0), key (seed_lo, seed_hi). */
    uint64_t seed = 0x0123456789abcdefULL, hist = 0xfedcba9876543210ULL;
    philox4x32_ctr_t c = { { 0x76543210u, 0xfedcba98u, 7, 0 } };
    philox4x32_key_t k = { { 0x89abcdefu, 0x01234567u } };
    philox4x32_ctr_t want = philox4x32(c, k), got = polmc_rng_block(seed, hist, 7);
    CHECK(want.v[0] == got.v[0] && want.v[1] == got.v[1] && want.v[2] == got.v[2] &&
          want.v[3] == got.v[3], "polmc_rng_block does not follow the METHOD §7 layout");

    /* u = ((x >> 8) + 0.5)·2^-24: the extremes stay strictly inside (0,1). */
    CHECK(polmc_u01(0) == 0.5 / 16777216.0, "u(0) = %.17g", polmc_u01(0));
    CHECK(polmc_u01(0xffffffffu) == 1.0 - 0.5 / 16777216.0, "u(max) = %.17g", polmc_u01(0xffffffffu));
    CHECK(polmc_u01(0xffffffffu) < 1.0 && polmc_u01(0) > 0.0, "u must be inside (0,1)");
    CHECK(polmc_u01(0x80000000u) == 0.5 + 0.5 / 16777216.0, "u(2^31) = %.17g", polmc_u01(0x80000000u));
    /* The low 8 bits are dropped. */
    CHECK(polmc_u01(0x12345600u) == polmc_u01(0x123456ffu), "low byte must not matter");

    /* A crude uniformity check on 2^16 draws: the mean within 4 SE of 1/2
     * (fails by chance with probability 6e-5 for a given seed). */
    double sum = 0;
    int n = 0;
    for (uint64_t h = 0; h < 16384; h++) {
        philox4x32_ctr_t r = polmc_rng_block(1, h, 0);
        for (int i = 0; i < 4; i++, n++) sum += polmc_u01(r.v[i]);
    }
    double se = sqrt(1.0 / 12 / n);
    CHECK(fabs(sum / n - 0.5) < 4 * se, "mean of u = %.6f", sum / n);
    return check_finish("test_rng");
}
