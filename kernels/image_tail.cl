/* The image series of a scoring event (docs/USER_GUIDE.md "The image series"): the
 * chains of orders 1..K, and with the stochastic series one sampled image of
 * order n > K with its importance weight (include/polmc/image_tail.h). */

/* The image chains from p with the emitter factors f_pol, f_sca (ps: the
 * polarized source whose light starts the chains, or −1): orders
 * 1..K exactly, then, with the stochastic series (TAIL), one image of order
 * n > K drawn from block POLMC_TAIL_BLOCK + event, times its weight W, the
 * same image for every lane (the reference's score_images).  The IMGK
 * channels get order K, or the drawn tail. */
static inline void add_images(const real *p, int pa, int pside, real sgn, int em, int both, int ps,
                              real f_pol, real f_sca, const detv *d, dscores *x,
                              event_id id EV_DECL TT_DECL SC_DECL)
{
#if IMAGES
    if (f_pol == 0 && f_sca == 0) return;
    if (KORD > 0) {
        image_sums is = image_chains(p, pa, pside, sgn, em, ps, d EV_PASS SC_PASS);
        x->det[POLMC_D_IMG_POL] += f_pol * is.pol;
        x->det[POLMC_D_IMG_SCA] += f_sca * is.sca;
        x->det[POLMC_D_Q] += f_pol * is.q;
        x->det[POLMC_D_U] += f_pol * is.u;
#if CARRY_V
        x->det[POLMC_D_V] += f_pol * is.v;
#endif
        if (!TAIL) {
            x->det[POLMC_D_IMGK_POL] += f_pol * is.polK;
            x->det[POLMC_D_IMGK_SCA] += f_sca * is.scaK;
        }
    }
    if (TAIL) {
        philox4x32_ctr_t v = polmc_rng_block(id.seed, id.index, POLMC_TAIL_BLOCK + id.event);
        int M = polmc_tail_order(polmc_tail_m(v.v[POLMC_TAIL_WORD_ORDER]), TT);
        uint n = (uint)KORD + 1u + (uint)M;
        uint C = polmc_tail_count(n);
        uint t = polmc_tail_pick(polmc_tail_m(v.v[POLMC_TAIL_WORD_IMAGE]), C);
        uint kt = polmc_tail_kt(t, C);
        int idx[3];
        /* an emitter lighting both sides of axis pa (a luminaire inside
         * the room): the side from word 2, weight 2 off the plane's own images */
        int sigma = pside ? -1 : 1;
        if (both) sigma = polmc_tail_m(v.v[POLMC_TAIL_WORD_SIDE]) < POLMC_TAIL_ONE / 2 ? 1 : -1;
        polmc_tail_image(n, t, pa, sigma, idx);
        /* a chain through a face with a = 0 is exactly 0 (left out: x + 0 = x) */
        int live = 1;
        for (int a = 0; a < 3; a++) live &= idx[a] >= ILO(a) && idx[a] <= IHI(a);
        if (live) {
            real W = ((real)16777216 / (real)(TT[M] - TT[M + 1])) * ((real)16777216 / (real)kt);
            if (both && idx[pa] != 0) W *= 2;
            image_term it = image_one(p, pa, pside, sgn, em, ps, idx[0], idx[1], idx[2], d EV_PASS SC_PASS);
            realv sp = f_pol * (W * it.pol), ss = f_sca * (W * it.sca);
            x->det[POLMC_D_IMG_POL] += sp;
            x->det[POLMC_D_IMG_SCA] += ss;
            x->det[POLMC_D_IMGK_POL] += sp;
            x->det[POLMC_D_IMGK_SCA] += ss;
            x->det[POLMC_D_Q] += f_pol * (W * it.q);
            x->det[POLMC_D_U] += f_pol * (W * it.u);
#if CARRY_V
            x->det[POLMC_D_V] += f_pol * (W * it.v);
#endif
        }
    }
#endif
}
