/* make test-accuracy: quick coarse versions of validation problems 1-5 and 7 with
 * the bands of docs/ACCURACY.md, each with its negative control, which must FAIL the
 * band. One line per check; the last line is "N passed, N failed". */
#include "val.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int npass = 0, nfail = 0;

/* in band? A negative control counts as rejected only if its run completed
 * and stayed finite: a control that blows up (error Inf or NaN) shows
 * nothing about the band. */
typedef int (*bandfn)(const vres *r);
static int finite_run(const vres *r) {
    int f = r->ok && isfinite(r->err) && isfinite(r->value);
    for (int k = 0; k < 4; k++) f &= isfinite(r->aux[k]);
    return f;
}
static void check(const char *name, const char *what, vres r, bandfn in, const char *band, int must_pass) {
    int inb = r.ok && in(&r);
    int good = must_pass ? inb : !inb && finite_run(&r);
    if (good) npass++; else nfail++;
    printf("%s %-44s %s  band %s  -> %s%s  (%.1f s)\n", good ? "PASS" : "FAIL", name, what, band,
           inb ? "in band" : finite_run(&r) ? "out of band" : "not finite or not completed",
           must_pass ? "" : " (control: must be out, and finite)", r.wall);
    fflush(stdout);
}

static int b1(const vres *r) { return r->err <= 1e-5; }
static int b2(const vres *r) { return r->err <= 0.02; }
/* dam break: see docs/ACCURACY.md, "Dam break: why the band is what it is" */
static int b3raw(const vres *r) { return r->err <= 0.20; }
static int b3shift(const vres *r) { return r->aux[3] <= 0.06 && r->aux[2] >= 0.0 && r->aux[2] <= 0.5; }
static int b3slope(const vres *r) { return fabs(r->aux[0] - r->aux[1]) <= 0.10 * r->aux[1]; }
static int b4(const vres *r) { return r->err <= 0.01; }
static int b5(const vres *r) { return r->err <= 3.0; }
/* column collapse: p7_collapse's err is 0 inside [0.8 Lube, 1.2 Lajeunesse] */
static int b7(const vres *r) { return r->err == 0.0; }
#define COLLAPSE_TEST_RES 16

int main(void) {
    int th = getenv("VAL_THREADS") ? atoi(getenv("VAL_THREADS")) : 2;
    char s[200];
    vres r;

    r = p1_free_fall(val_cfg(64, 0.5f, 4, th, V_REAL));
    snprintf(s, sizeof s, "rel err %.3g", r.err);
    check("1 free fall, jelly block, 64 cells", s, r, b1, "<= 1e-5", 1);
    r = p1_free_fall(val_cfg(64, 0.5f, 4, th, V_CONTROL));
    snprintf(s, sizeof s, "rel err %.3g", r.err);
    check("1 control: gravity off", s, r, b1, "<= 1e-5", 0);

    r = p2_hydrostatic(val_cfg(20, 0.5f, 4, th, V_REAL));
    snprintf(s, sizeof s, "p_base %.1f Pa vs rho g H %.1f Pa, rel err %.4f", r.value, r.exact, r.err);
    check("2 hydrostatic base pressure, 20 cells over H", s, r, b2, "<= 0.02", 1);
    r = p2_hydrostatic(val_cfg(20, 0.5f, 4, th, V_CONTROL));
    snprintf(s, sizeof s, "p_base %.1f Pa vs %.1f Pa, rel err %.4f", r.value, r.exact, r.err);
    check("2 control: gravity off", s, r, b2, "<= 0.02", 0);

    vres d = p3_dam_break(val_cfg(24, 0.5f, 4, th, V_REAL));
    snprintf(s, sizeof s, "max |dZ|/Z over T in [1,3.5] %.4f", d.err);
    check("3 dam break, 24 cells over a: raw error", s, d, b3raw, "<= 0.20 (evidence)", 1);
    snprintf(s, sizeof s, "best shift dT %.2f, error after it %.4f", d.aux[2], d.aux[3]);
    check("3 dam break: error after a release-delay shift", s, d, b3shift, "<= 0.06, dT in [0,0.5]", 1);
    snprintf(s, sizeof s, "dZ/dT %.3f vs data %.3f", d.aux[0], d.aux[1]);
    check("3 dam break: late slope dZ/dT over T in [2,3.5]", s, d, b3slope, "within 10%", 1);
    vres dc = p3_dam_break(val_cfg(24, 0.5f, 4, th, V_CONTROL));
    snprintf(s, sizeof s, "max |dZ|/Z %.4f", dc.err);
    check("3 control: gravity g/4, raw error", s, dc, b3raw, "<= 0.20", 0);
    snprintf(s, sizeof s, "best shift dT %.2f, error after it %.4f", dc.aux[2], dc.aux[3]);
    check("3 control: error after shift", s, dc, b3shift, "<= 0.06, dT in [0,0.5]", 0);
    snprintf(s, sizeof s, "dZ/dT %.3f vs data %.3f", dc.aux[0], dc.aux[1]);
    check("3 control: late slope", s, dc, b3slope, "within 10%", 0);

    r = p4_bar(val_cfg(64, 0.5f, 4, th, V_REAL));
    snprintf(s, sizeof s, "period %.5f s vs 4L/c %.5f s, rel err %.4f, decay/period %.4f", r.value, r.exact, r.err,
             r.aux[0]);
    check("4 elastic bar fixed-free, 64 cells over L", s, r, b4, "<= 0.01", 1);
    r = p4_bar(val_cfg(64, 0.5f, 4, th, V_CONTROL));
    snprintf(s, sizeof s, "period %.5f s vs %.5f s, rel err %.4f", r.value, r.exact, r.err);
    check("4 control: E 4% too stiff", s, r, b4, "<= 0.01", 0);

    r = p5_sand(val_cfg(128, 0.5f, 4, th, V_REAL));
    snprintf(s, sizeof s, "slope %.2f deg vs friction angle %.1f deg", r.value, r.exact);
    check("5 sand angle of repose (slow pour), 128 cells/m", s, r, b5, "within 3 deg", 1);
    r = p5_sand(val_cfg(128, 0.5f, 4, th, V_CONTROL));
    snprintf(s, sizeof s, "slope %.2f deg vs friction angle %.1f deg", r.value, r.exact);
    check("5 control: frictionless floor", s, r, b5, "within 3 deg", 0);

    /* 7: the column collapse at a short and a tall column, L0 of COLLAPSE_TEST_RES cells */
    static const double ca[2] = {1.0, 8.0};
    for (int k = 0; k < 2; k++) {
        vcfg c = val_cfg(COLLAPSE_TEST_RES, 0.5f, 4, th, V_REAL);
        c.aspect = ca[k];
        r = p7_collapse(c);
        snprintf(s, sizeof s, "runout %.3f, H_f/L0 %.3f (band %.3f-%.3f)", r.value, r.aux[0], 0.8 * collapse_lube(ca[k]),
                 1.2 * collapse_lajeunesse(ca[k]));
        char name[80];
        snprintf(name, sizeof name, "7 column collapse a = %g, %d cells over L0", ca[k], COLLAPSE_TEST_RES);
        check(name, s, r, b7, "[0.8 Lube, 1.2 Lajeunesse]", 1);
    }
    {
        vcfg c = val_cfg(COLLAPSE_TEST_RES, 0.5f, 4, th, V_CONTROL);
        c.aspect = ca[0];
        r = p7_collapse(c);
        snprintf(s, sizeof s, "runout %.3f (band %.3f-%.3f)", r.value, 0.8 * collapse_lube(ca[0]), 1.2 * collapse_lajeunesse(ca[0]));
        check("7 control: a column of water, a = 1", s, r, b7, "[0.8 Lube, 1.2 Lajeunesse]", 0);
    }

    printf("%d passed, %d failed\n", npass, nfail);
    return nfail ? 1 : 0;
}
