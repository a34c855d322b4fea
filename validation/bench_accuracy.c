/* make bench-accuracy: the run-time-against-error sweeps of issue 5.
 * For every problem: a resolution sweep, a CFL sweep and a particles-per-cell
 * sweep; each configuration runs REPEATS times (median wall time, monotonic
 * clock, fixed thread count). Writes build/accuracy/<problem>.csv, plots
 * docs/accuracy/<problem>.png and the measured tables docs/accuracy/tables.md,
 * which docs/ACCURACY.md is assembled from. */
#include "val.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static int REPEATS = 3, THREADS = 2;
static FILE *tables;

typedef struct run {
    const char *sweep;
    vcfg c;
    vres r;
    double wall_med, wall_min, wall_max;
    double err; /* the error plotted */
} run;

static int cmpd(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static run do_run(const char *pname, vres (*f)(vcfg), const char *sweep, int res, float cfl, int ppc, int variant) {
    run u;
    memset(&u, 0, sizeof u);
    u.sweep = sweep;
    u.c = val_cfg(res, cfl, ppc, THREADS, variant);
    double w[16];
    for (int k = 0; k < REPEATS; k++) {
        vres r = f(u.c);
        if (k == 0) u.r = r;
        w[k] = r.wall;
    }
    qsort(w, (size_t)REPEATS, sizeof w[0], cmpd);
    u.wall_med = w[REPEATS / 2];
    u.wall_min = w[0];
    u.wall_max = w[REPEATS - 1];
    u.err = u.r.err;
    fprintf(stderr, "  %-10s %-5s res %4d cfl %.2f ppc %2d: err %.4g  wall %.3f s (min %.3f max %.3f) substeps %lld\n",
            pname, sweep, res, (double)cfl, ppc, u.err, u.wall_med, u.wall_min, u.wall_max, u.r.substeps);
    return u;
}

static void write_csv(const char *name, run *u, int n, const char *auxnames) {
    char path[256];
    snprintf(path, sizeof path, "build/accuracy/%s.csv", name);
    FILE *f = fopen(path, "w");
    if (!f) { perror(path); return; }
    fprintf(f, "problem,sweep,res,cfl,ppc,threads,ok,value,exact,err,%s,wall_median_s,wall_min_s,wall_max_s,substeps,particles\n",
            auxnames);
    for (int i = 0; i < n; i++)
        fprintf(f, "%s,%s,%d,%.3f,%d,%d,%d,%.9g,%.9g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6f,%.6f,%.6f,%lld,%d\n", name, u[i].sweep,
                u[i].c.res, (double)u[i].c.cfl, u[i].c.ppc, u[i].c.threads, u[i].r.ok, u[i].r.value, u[i].r.exact, u[i].err,
                u[i].r.aux[0], u[i].r.aux[1], u[i].r.aux[2], u[i].r.aux[3], u[i].wall_med, u[i].wall_min, u[i].wall_max,
                u[i].r.substeps, u[i].r.particles);
    fclose(f);
}

static void plot(const char *name, const char *title, const char *ylab, run *u, int n) {
    /* each sweep's series, with the base configuration (the resolution-sweep
     * run at the sweep's resolution) included, ordered by the swept parameter */
    static double xs[3][64], ys[3][64], key[3][64];
    int cnt[3] = {0, 0, 0};
    const char *sw[3] = {"res", "cfl", "ppc"};
    for (int k = 0; k < 3; k++) {
        int base_res = -1;
        for (int i = 0; i < n; i++) if (!strcmp(u[i].sweep, sw[k])) { base_res = u[i].c.res; break; }
        for (int i = 0; i < n; i++) {
            int take = !strcmp(u[i].sweep, sw[k]) || (k > 0 && !strcmp(u[i].sweep, "res") && u[i].c.res == base_res);
            if (!take || cnt[k] >= 64) continue;
            double kv = k == 0 ? u[i].c.res : k == 1 ? (double)u[i].c.cfl : u[i].c.ppc;
            int j = cnt[k]++;
            while (j > 0 && key[k][j - 1] > kv) {
                key[k][j] = key[k][j - 1]; xs[k][j] = xs[k][j - 1]; ys[k][j] = ys[k][j - 1];
                j--;
            }
            key[k][j] = kv; xs[k][j] = u[i].wall_med; ys[k][j] = u[i].err;
        }
    }
    vseries s[3] = {{xs[0], ys[0], cnt[0], 0xd62728, 1, "RESOLUTION"},
                    {xs[1], ys[1], cnt[1], 0x1f77b4, 1, "CFL"},
                    {xs[2], ys[2], cnt[2], 0x2ca02c, 1, "PARTICLES/CELL"}};
    char path[256];
    snprintf(path, sizeof path, "docs/accuracy/%s.png", name);
    png_loglog(path, title, "WALL TIME (S), MEDIAN OF RUNS", ylab, s, 3);
}

/* Pareto front membership over all runs of a problem */
static int on_front(run *u, int n, int i) {
    if (!isfinite(u[i].err)) return 0;
    for (int j = 0; j < n; j++)
        if (j != i && isfinite(u[j].err) &&
            ((u[j].wall_med <= u[i].wall_med && u[j].err < u[i].err) || (u[j].wall_med < u[i].wall_med && u[j].err <= u[i].err)))
            return 0;
    return 1;
}

static void table(const char *title, const char *errname, run *u, int n, const char *extra, int extra_idx) {
    fprintf(tables, "\n### %s\n\n| sweep | res | CFL | ppc | %s | %s | wall median (s) | min-max (s) | substeps | particles | Pareto |\n"
                    "|---|---|---|---|---|---|---|---|---|---|---|\n", title, errname, extra);
    for (int i = 0; i < n; i++) {
        char ex[32];
        if (extra_idx >= 0) snprintf(ex, sizeof ex, "%.4g", u[i].r.aux[extra_idx]);
        else snprintf(ex, sizeof ex, "%.6g", u[i].r.value);
        fprintf(tables, "| %s | %d | %.2f | %d | %.4g | %s | %.3f | %.3f-%.3f | %lld | %d | %s |\n", u[i].sweep, u[i].c.res,
                (double)u[i].c.cfl, u[i].c.ppc, u[i].err, ex, u[i].wall_med, u[i].wall_min, u[i].wall_max, u[i].r.substeps,
                u[i].r.particles, on_front(u, n, i) ? "yes" : "");
    }
    fflush(tables);
}

#define SWEEP(arr, n, name, f, base_res, base_cfl, base_ppc, RES, CFL, PPC, variant)                              \
    do {                                                                                                       \
        int rs[] = RES; float cf[] = CFL; int pp[] = PPC;                                                       \
        for (size_t k = 0; k < sizeof rs / sizeof rs[0]; k++) arr[n++] = do_run(name, f, "res", rs[k], base_cfl, base_ppc, variant); \
        for (size_t k = 0; k < sizeof cf / sizeof cf[0]; k++) arr[n++] = do_run(name, f, "cfl", base_res, cf[k], base_ppc, variant); \
        for (size_t k = 0; k < sizeof pp / sizeof pp[0]; k++) arr[n++] = do_run(name, f, "ppc", base_res, base_cfl, pp[k], variant); \
    } while (0)
#define L(...) {__VA_ARGS__}

/* --replot: redraw the PNGs under docs/accuracy from the CSVs under build/accuracy (no runs) */
static const char *PN[6] = {"free_fall", "hydrostatic", "dam_break", "bar", "sand", "disks"};
static const char *PT[6] = {"1 FREE FALL: REL. ERROR VS CLOSED FORM", "2 HYDROSTATIC COLUMN: BASE PRESSURE ERROR",
                            "3 DAM BREAK: FRONT VS FINEST RUN (48 CELLS/A)", "4 ELASTIC BAR: PERIOD ERROR VS 4L/C",
                            "5 SAND: |ANGLE OF REPOSE - FRICTION ANGLE|", "6 COLLIDING DISKS: MOMENTUM DRIFT"};
static const char *PY[6] = {"REL. ERROR", "REL. ERROR OF P_BASE", "MAX REL. DIFF. OF Z", "REL. ERROR OF PERIOD",
                            "ERROR (DEGREES)", "MAX |P| / |P_DISK|"};
static int replot(void) {
    static run u[64];
    static char sweeps[64][8];
    for (int p = 0; p < 6; p++) {
        char path[256], line[1024];
        snprintf(path, sizeof path, "build/accuracy/%s.csv", PN[p]);
        FILE *f = fopen(path, "r");
        if (!f) { perror(path); continue; }
        int n = 0;
        if (!fgets(line, sizeof line, f)) { fclose(f); continue; }
        while (n < 64 && fgets(line, sizeof line, f)) {
            /* problem,sweep,res,cfl,ppc,threads,ok,value,exact,err,a0,a1,a2,a3,wall_median,... */
            char *tok[20];
            int k = 0;
            for (char *t = strtok(line, ","); t && k < 20; t = strtok(NULL, ",")) tok[k++] = t;
            if (k < 15) continue;
            memset(&u[n], 0, sizeof u[n]);
            snprintf(sweeps[n], sizeof sweeps[n], "%s", tok[1]);
            u[n].sweep = sweeps[n];
            u[n].c.res = atoi(tok[2]);
            u[n].c.cfl = (float)atof(tok[3]);
            u[n].c.ppc = atoi(tok[4]);
            u[n].err = strtod(tok[9], NULL);
            u[n].wall_med = strtod(tok[14], NULL);
            n++;
        }
        fclose(f);
        plot(PN[p], PT[p], PY[p], u, n);
        fprintf(stderr, "replotted %s (%d runs)\n", PN[p], n);
    }
    return 0;
}

int main(int argc, char **argv) {
    if (getenv("REPEATS")) REPEATS = atoi(getenv("REPEATS"));
    if (REPEATS < 1 || REPEATS > 15) REPEATS = 3;
    if (getenv("VAL_THREADS")) THREADS = atoi(getenv("VAL_THREADS"));
    if (argc > 1 && !strcmp(argv[1], "--replot")) return replot();
    const char *only = argc > 1 ? argv[1] : NULL;
    mkdir("build", 0777); mkdir("build/accuracy", 0777); mkdir("docs", 0777); mkdir("docs/accuracy", 0777);
    tables = fopen(only ? "build/accuracy/tables_partial.md" : "docs/accuracy/tables.md", "w");
    if (!tables) { perror("tables"); return 1; }
    fprintf(tables, "<!-- generated by make bench-accuracy (validation/bench_accuracy.c); %d runs per configuration, %d threads -->\n",
            REPEATS, THREADS);
    static run u[64];
    int n;

    if (!only || !strcmp(only, "free_fall")) {
        fprintf(stderr, "[1/6] free fall\n");
        n = 0;
        SWEEP(u, n, "free_fall", p1_free_fall, 64, 0.5f, 4, L(32, 64, 128), L(0.2f, 0.35f, 0.7f, 0.9f), L(2, 9), V_REAL);
        write_csv("free_fall", u, n, "aux0,aux1,aux2,aux3");
        plot("free_fall", "1 FREE FALL: REL. ERROR VS CLOSED FORM", "REL. ERROR", u, n);
        table("1. Free fall (relative error of the displacement vs the discrete closed form)", "rel. error", u, n, "dy (m)", -1);
    }
    if (!only || !strcmp(only, "hydrostatic")) {
        fprintf(stderr, "[2/6] hydrostatic column\n");
        n = 0;
        SWEEP(u, n, "hydrostatic", p2_hydrostatic, 20, 0.5f, 4, L(10, 20, 40, 80), L(0.25f, 0.75f, 0.9f), L(2, 9), V_REAL);
        write_csv("hydrostatic", u, n, "profile_rms,aux1,aux2,aux3");
        plot("hydrostatic", "2 HYDROSTATIC COLUMN: BASE PRESSURE ERROR", "REL. ERROR OF P_BASE", u, n);
        table("2. Hydrostatic column (relative error of the base pressure vs rho g H; profile rms per particle)",
              "rel. error", u, n, "profile rms", 0);
        fprintf(tables, "\nObserved order of the base-pressure error (resolution sweep):");
        for (int i = 0; i + 1 < n && !strcmp(u[i + 1].sweep, "res"); i++)
            fprintf(tables, " %d->%d cells: %.2f;", u[i].c.res, u[i + 1].c.res,
                    log(u[i].err / u[i + 1].err) / log((double)u[i + 1].c.res / u[i].c.res));
        fprintf(tables, " overall 10->80: %.2f\n", log(u[0].err / u[3].err) / log(8.0));
    }
    if (!only || !strcmp(only, "dam_break")) {
        fprintf(stderr, "[3/6] dam break\n");
        n = 0;
        SWEEP(u, n, "dam_break", p3_dam_break, 24, 0.5f, 4, L(12, 24, 48), L(0.25f, 0.75f, 0.9f), L(2, 9), V_REAL);
        /* the plotted error: against the finest run (self-convergence), max over T in [1, 3.5] */
        run ref = u[2];
        for (int i = 0; i < n; i++) {
            double e = 0;
            for (int k = 0; k < u[i].r.nseries && k < ref.r.nseries; k++) {
                double T = 0.05 * (k + 1);
                if (T < 1.0 - 1e-9 || T > 3.5 + 1e-9) continue;
                e = fmax(e, fabs(u[i].r.series[k] - ref.r.series[k]) / ref.r.series[k]);
            }
            u[i].r.aux[1] = u[i].r.err; /* keep the error against the experiment */
            u[i].err = (i == 2) ? NAN : e;
        }
        write_csv("dam_break", u, n, "slope,err_vs_experiment,best_shift,err_after_shift");
        plot("dam_break", "3 DAM BREAK: FRONT VS FINEST RUN (48 CELLS/A)", "MAX REL. DIFF. OF Z", u, n);
        table("3. Dam break (error: max |Z - Z_48|/Z_48 over T in [1,3.5] against the 48-cell run; "
              "next column: max error against Martin & Moyce)", "vs 48 cells", u, n, "vs experiment", 1);
        fprintf(tables, "\n| sweep | res | CFL | ppc | max err vs data | dZ/dT (T 2-3.5) | data dZ/dT | best shift dT | err after shift |\n|---|---|---|---|---|---|---|---|---|\n");
        for (int i = 0; i < n; i++)
            fprintf(tables, "| %s | %d | %.2f | %d | %.4f | %.3f | %.3f | %.2f | %.4f |\n", u[i].sweep, u[i].c.res, (double)u[i].c.cfl,
                    u[i].c.ppc, u[i].r.aux[1], u[i].r.aux[0], 1.372, u[i].r.aux[2], u[i].r.aux[3]);
        /* the investigation variants at 24 cells */
        const char *vn[] = {"hydrostatic start behind a gate (the test config)", "gravity g/4 (control)",
                            "released at J = 1 (mpm88-like)", "K x 10 (c = 45 m/s)", "floor friction 0.1",
                            "K / 10 (c = 4.5 m/s)", "sticky (no-slip) floor and walls"};
        fprintf(tables, "\n#### Dam break variants, 24 cells over a, CFL 0.5, 4 ppc (one run each)\n\n"
                        "| variant | max err vs data | dZ/dT | best shift dT | err after shift | Z at T=1.2 / data |\n|---|---|---|---|---|---|\n");
        for (int v = 0; v <= V_ALT5; v++) {
            vres r = p3_dam_break(val_cfg(24, 0.5f, 4, THREADS, v));
            fprintf(stderr, "  dam_break variant %d: err %.4f\n", v, r.err);
            fprintf(tables, "| %s | %.4f | %.3f | %.2f | %.4f | %.3f / %.3f |\n", vn[v], r.err, r.aux[0], r.aux[2], r.aux[3],
                    r.series[23], 1.461);
        }
        fprintf(tables, "\n#### Front Z(T), test config, against the data\n\n| T | data | 12 cells | 24 cells | 48 cells |\n|---|---|---|---|---|\n");
        double mT[64], mZ[64];
        int mn = mm_load(getenv("MM_DATA") ? getenv("MM_DATA") : "validation/data/martin_moyce_1952.csv", mT, mZ, 64);
        for (int k = 9; k < u[0].r.nseries && k < 72; k += 5) {
            double T = 0.05 * (k + 1);
            fprintf(tables, "| %.2f | %.3f | %.3f | %.3f | %.3f |\n", T, mn > 1 ? mm_interp(mT, mZ, mn, T) : NAN, u[0].r.series[k],
                    u[1].r.series[k], u[2].r.series[k]);
        }
    }
    if (!only || !strcmp(only, "bar")) {
        fprintf(stderr, "[4/6] elastic bar\n");
        n = 0;
        SWEEP(u, n, "bar", p4_bar, 64, 0.5f, 4, L(16, 32, 64, 128), L(0.25f, 0.75f, 0.9f), L(1, 9), V_REAL);
        write_csv("bar", u, n, "decay_per_period,aux1,aux2,aux3");
        plot("bar", "4 ELASTIC BAR: PERIOD ERROR VS 4L/C", "REL. ERROR OF PERIOD", u, n);
        table("4. Elastic bar, fixed-free (relative period error vs 4L/c; amplitude decay per period)", "rel. error", u, n,
              "decay/period", 0);
        vres j = p4_bar(val_cfg(64, 0.5f, 4, THREADS, V_ALT1));
        fprintf(tables, "\nWith the library's jittered fill instead of a lattice (64 cells, CFL 0.5, 4 ppc): period error %.4f, decay/period %.4f\n",
                j.err, j.aux[0]);
    }
    if (!only || !strcmp(only, "sand")) {
        fprintf(stderr, "[5/6] sand pile\n");
        n = 0;
        SWEEP(u, n, "sand", p5_sand, 128, 0.5f, 4, L(64, 128, 192), L(0.3f, 0.8f), L(9), V_REAL);
        write_csv("sand", u, n, "friction_angle,left_flank,right_flank,aux3");
        plot("sand", "5 SAND: |ANGLE OF REPOSE - FRICTION ANGLE|", "ERROR (DEGREES)", u, n);
        table("5. Sand pile, slow pour (|slope angle - friction angle|, degrees; next column: the angle)", "error (deg)", u, n,
              "angle (deg)", -1);
        vres cpl = p5_sand(val_cfg(128, 0.5f, 4, THREADS, V_ALT1));
        vres f40 = p5_sand(val_cfg(128, 0.5f, 4, THREADS, V_ALT2));
        fprintf(tables, "\nColumn collapse (0.2 m square column, 128 cells/m): slope %.2f deg. Slow pour with friction angle 40: %.2f deg.\n",
                cpl.value, f40.value);
    }
    if (!only || !strcmp(only, "disks")) {
        fprintf(stderr, "[6/6] colliding disks\n");
        n = 0;
        SWEEP(u, n, "disks", p6_disks, 64, 0.5f, 4, L(32, 64, 128), L(0.25f, 0.75f, 0.9f), L(2, 9), V_REAL);
        write_csv("disks", u, n, "ke_after_over_before,aux1,ke_min_over_before,aux3");
        plot("disks", "6 COLLIDING DISKS: MOMENTUM DRIFT", "MAX |P| / |P_DISK|", u, n);
        table("6. Colliding jelly disks (max |total momentum| / one disk's momentum; KE after / before)", "momentum drift", u, n,
              "KE after/before", 0);
    }
    fclose(tables);
    fprintf(stderr, "wrote build/accuracy/*.csv, docs/accuracy/*.png, docs/accuracy/tables.md\n");
    return 0;
}
