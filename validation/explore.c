/* ad-hoc runner: explore PROBLEM RES CFL PPC VARIANT [ASPECT] (VERBOSE=1: time series; PROFILE=1: the collapse deposit)
 *                explore peer DUMP...   (Taichi dam-break dumps of bench/peers.py --dam-break,
 *                                        measured with libmpm's dam_front and dam_metrics)
 *                explore peers DIR TAG... (one markdown row per TAG and resolution 12, 24, 48: the
 *                                        median and range over the runs DIR/dam_TAG_res<R>_run<K>.bin) */
#include "val.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
static int cmpd(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}
static double med(double *v, int n) {
    qsort(v, (size_t)n, sizeof v[0], cmpd);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
static int peers(const char *dir, int ntag, char **tags) {
    printf("| config | cells/a | runs | E | ppc | dt | err vs data: median (min-max) | dZ/dT | best shift dT | err after shift | "
           "Z(T=1.2) (data 1.461) | wall (s) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int t = 0; t < ntag; t++)
        for (int ri = 0; ri < 3; ri++) {
            int res = 12 << ri, n = 0;
            double e[16], sl[16], sh[16], ea[16], z[16], w[16], lo = 1e9, hi = 0;
            vpeer h, hk;
            memset(&h, 0, sizeof h);
            for (int k = 0; k < 16; k++) {
                char path[512];
                vres r;
                snprintf(path, sizeof path, "%s/dam_%s_res%d_run%d.bin", dir, tags[t], res, k);
                if (dam_peer_load(path, &hk, &r)) continue;
                h = hk;
                e[n] = r.err; sl[n] = r.aux[0]; sh[n] = r.aux[2]; ea[n] = r.aux[3]; z[n] = r.series[23]; w[n] = r.wall;
                if (r.err < lo) lo = r.err;
                if (r.err > hi) hi = r.err;
                n++;
            }
            if (!n) continue;
            printf("| %s | %d | %d | %g | %g | %.3g | %.4f (%.4f-%.4f) | %.3f | %.2f | %.4f | %.3f | %.3f |\n", tags[t], res, n,
                   h.E, h.ppc, h.dt, med(e, n), lo, hi, med(sl, n), med(sh, n), med(ea, n), med(z, n), med(w, n));
        }
    return 0;
}
int main(int argc, char **argv) {
    if (getenv("PEER_STRIDE")) dam_peer_stride = atoi(getenv("PEER_STRIDE"));
    if (argc > 3 && !strcmp(argv[1], "peers")) return peers(argv[2], argc - 3, argv + 3);
    if (argc > 2 && !strcmp(argv[1], "peer")) {
        int bad = 0;
        for (int i = 2; i < argc; i++) {
            vpeer h;
            vres r;
            if (dam_peer_load(argv[i], &h, &r)) { fprintf(stderr, "%s: unreadable\n", argv[i]); bad = 1; continue; }
            printf("%s: res %d particles %d E %g ppc %g dt %.3g substeps %lld wall %.3fs: err %.4f (Z %.3f vs %.3f) "
                   "dZ/dT %.3f (data %.3f) shift %.2f err after %.4f Z(T=1.2) %.3f\n",
                   argv[i], h.res, h.particles, h.E, h.ppc, h.dt, r.substeps, r.wall, r.err, r.value, r.exact, r.aux[0],
                   r.aux[1], r.aux[2], r.aux[3], r.nseries > 23 ? r.series[23] : 0.0);
            if (getenv("SERIES"))
                for (int k = 0; k < r.nseries; k++) printf("  T %.2f Z %.4f\n", h.dT * (k + 1), r.series[k]);
        }
        return bad;
    }
    if (argc < 6) { fprintf(stderr, "usage: explore P RES CFL PPC VARIANT [ASPECT] | explore peer DUMP...\n"); return 2; }
    vcfg c = val_cfg(atoi(argv[2]), (float)atof(argv[3]), atoi(argv[4]), 2, atoi(argv[5]));
    c.verbose = getenv("VERBOSE") != NULL;
    c.aspect = argc > 6 ? atof(argv[6]) : 0.0;
    if (getenv("VAL_THREADS")) c.threads = atoi(getenv("VAL_THREADS"));
    vres (*f[])(vcfg) = {0, p1_free_fall, p2_hydrostatic, p3_dam_break, p4_bar, p5_sand, p6_disks, p7_collapse};
    vres r = f[atoi(argv[1])](c);
    if (atoi(argv[1]) == 7 && getenv("PROFILE"))
        for (int k = 0; k < r.nseries; k++) printf("x/L0 %.4f h/L0 %.4f\n", (k + 0.5) / 8.0, r.series[k]);
    printf("P%s res %d cfl %g ppc %d var %d: ok %d value %.6g exact %.6g err %.4g aux %.4g %.4g %.4g %.4g wall %.2fs substeps %lld particles %d\n",
           argv[1], c.res, c.cfl, c.ppc, c.variant, r.ok, r.value, r.exact, r.err, r.aux[0], r.aux[1], r.aux[2], r.aux[3],
           r.wall, r.substeps, r.particles);
    return 0;
}
