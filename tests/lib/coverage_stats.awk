# The coverage of polmc's standard errors: how often independent
# short runs land within 1, 2 and 3 of their reported SEs of the truth, and
# the standard deviation of their z-scores.  Used by bench/coverage.sh and by
# the CTest coverage_calibration (tests/validation/coverage.cmake).
#
#   awk -F, -f tests/lib/coverage_stats.awk [-v se_scale=S] TRUTH.csv RUNS.csv
#
# TRUTH.csv, no header:  case,detector,quantity,truth,truth_se
# RUNS.csv,  no header:  case,histories,seed,detector,quantity,x,se,se_batch
#   (se_batch empty where the run reported no batch-means SE)
# Output (CSV with a header), one row per case, histories, detector, quantity
# and SE kind ("history": the per-history SE *_se, "batch": *_se_batch):
#   case,histories,detector,quantity,se_kind,runs,undefined,truth,truth_se,
#   within_1se,within_2se,within_3se,sd_z,mean_z,max_abs_z,kurtosis_z
#
# For each run  z = (x − truth) / sqrt((se_scale·se)² + truth_se²):  the
# truth's own error is folded in.  within_kse is the fraction of runs with
# |z| ≤ k; sd_z the sample standard deviation of z (about its mean, n − 1);
# mean_z its mean; kurtosis_z the excess kurtosis of z (m4/m2² − 3, central
# moments): 0 for a normal z, > 0 for heavy tails.  For a correct SE
# (z ~ N(0, 1)): 0.683, 0.954, 0.997, 1, 0, 0.
# A run whose SE is 0 or missing has no z: it is counted in `undefined` and
# left out of the rest.  se_scale (default 1) multiplies the short runs' SEs,
# not the truth's: se_scale = 0.7 is what an SE understated by 30 % would give
# (the CTest's failing variant).  Rows are written in the order their groups
# first appear.
BEGIN {
    if (se_scale == "") se_scale = 1
    OFS = ","
}
FNR == NR {                             # the truth
    key = $1 SUBSEP $2 SUBSEP $3
    truth[key] = $4; truth_se[key] = $5
    next
}
{
    if (NF < 8) { print "coverage_stats.awk: " FILENAME ":" FNR ": want 8 fields, got " NF > "/dev/stderr"; bad = 1; exit 1 }
    tkey = $1 SUBSEP $4 SUBSEP $5
    if (!(tkey in truth)) { print "coverage_stats.awk: no truth for " $1 ", " $4 ", " $5 > "/dev/stderr"; bad = 1; exit 1 }
    add($1 SUBSEP $2 SUBSEP $4 SUBSEP $5 SUBSEP "history", $6, $7, truth[tkey], truth_se[tkey])
    if ($8 != "")
        add($1 SUBSEP $2 SUBSEP $4 SUBSEP $5 SUBSEP "batch", $6, $8, truth[tkey], truth_se[tkey])
}
function add(g, x, se, t, tse,    z, d) {
    if (!(g in n)) { order[++ngroups] = g; n[g] = 0; undef[g] = 0; tv[g] = t; tsv[g] = tse }
    if (se == "" || se + 0 <= 0) { undef[g]++; return }
    d = sqrt((se_scale * se) ^ 2 + tse ^ 2)
    z = (x - t) / d
    n[g]++; sz[g] += z; szz[g] += z * z; s3[g] += z ^ 3; s4[g] += z ^ 4
    if (z < 0) z = -z
    if (z <= 1) w1[g]++
    if (z <= 2) w2[g]++
    if (z <= 3) w3[g]++
    if (z > zmax[g]) zmax[g] = z
}
END {
    if (bad) exit 1
    print "case,histories,detector,quantity,se_kind,runs,undefined,truth,truth_se,within_1se,within_2se,within_3se,sd_z,mean_z,max_abs_z,kurtosis_z"
    for (i = 1; i <= ngroups; i++) {
        g = order[i]; split(g, f, SUBSEP); m = n[g]
        if (m == 0) { print f[1], f[2], f[3], f[4], f[5], 0, undef[g], tv[g], tsv[g], "", "", "", "", "", "", ""; continue }
        mean = sz[g] / m
        v = m > 1 ? (szz[g] - m * mean * mean) / (m - 1) : 0
        sd = v > 0 ? sqrt(v) : 0
        # central moments from the raw sums
        m2 = szz[g] / m - mean ^ 2
        m4 = s4[g] / m - 4 * mean * s3[g] / m + 6 * mean ^ 2 * szz[g] / m - 3 * mean ^ 4
        kurt = m2 > 0 ? sprintf("%.2f", m4 / (m2 * m2) - 3) : ""
        printf "%s,%s,%s,%s,%s,%d,%d,%s,%s,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%s\n", f[1], f[2], f[3], f[4], f[5],
            m, undef[g], tv[g], tsv[g], w1[g] / m, w2[g] / m, w3[g] / m, sd, mean, zmax[g], kurt
    }
}
