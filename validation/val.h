/* libmpm validation suite: problems with published answers, run
 * through the public API only. Each problem is one function taking a
 * configuration (resolution, CFL, particles per cell, threads, variant) and
 * returning its error metric and its cost. */
#ifndef VAL_H
#define VAL_H

#include "mpm.h"

/* variant codes shared by all problems */
enum {
    V_REAL = 0,    /* the configuration under test */
    V_CONTROL = 1, /* the deliberately wrong configuration that must fail the band */
    V_ALT1 = 2,    /* problem-specific investigation variants (see each problem) */
    V_ALT2 = 3,
    V_ALT3 = 4,
    V_ALT4 = 5,
    V_ALT5 = 6
};

typedef struct vcfg {
    int res;       /* cells across the problem's length scale */
    float cfl;     /* CFL number of the world */
    int ppc;       /* particles per cell of the fills */
    int threads;   /* OpenMP threads (0 = default) */
    int variant;   /* V_* */
    int verbose;   /* print time series to stderr */
    double aspect; /* column collapse: the aspect ratio a = H0/L0 (0: 1) */
} vcfg;

typedef struct vres {
    int ok;            /* 1 if the run completed (no library error) */
    double value;      /* the measured quantity (problem specific) */
    double exact;      /* its reference value */
    double err;        /* the error metric checked against the band */
    double aux[4];     /* extra metrics (problem specific) */
    double wall;       /* wall time of the run, s */
    long long substeps;
    int particles;
    int nseries;       /* dam break: the front Z(T) at T = 0.05 k */
    double series[128];
} vres;

double val_now(void);
vcfg val_cfg(int res, float cfl, int ppc, int threads, int variant);

vres p1_free_fall(vcfg c);
vres p2_hydrostatic(vcfg c);
vres p3_dam_break(vcfg c);
vres p4_bar(vcfg c);
vres p5_sand(vcfg c);
vres p6_disks(vcfg c);
vres p7_collapse(vcfg c);

/* column collapse: the experiments' runout (Lf - L0)/L0 against the aspect
 * ratio a, each law's two branches joined where they cross */
double collapse_lube(double a);       /* Lube et al. 2005: 1.2 a, 1.9 a^(2/3) */
double collapse_lajeunesse(double a); /* Lajeunesse et al. 2005: 1.8 a, 2.3 a^(2/3) */

/* dam break pieces shared with the Taichi peer (bench/peers.py --dam-break) */
double dam_front(const float *xy, const float *J, int np, double vol0, double dx, double a, double xwall);
int dam_metrics(const double *Zs, int ns, double dT, vres *r);
typedef struct vpeer {   /* the header of a peer dump */
    int res, particles, frames, substeps, threads, run;
    double a, dx, xwall, vol0, g, dT, wall, load, E, ppc, dt;
} vpeer;
int dam_peer_load(const char *path, vpeer *h, vres *r);
extern int dam_peer_stride; /* investigation only (default 1): measure every k-th particle of a dump */

/* Martin & Moyce data (validation/data/martin_moyce_1952.csv) */
int mm_load(const char *path, double *T, double *Z, int max);
double mm_interp(const double *T, const double *Z, int n, double t);

#endif
