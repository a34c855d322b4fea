/* ad-hoc runner: explore PROBLEM RES CFL PPC VARIANT [verbose] */
#include "val.h"
#include <stdio.h>
#include <stdlib.h>
int main(int argc, char **argv) {
    if (argc < 6) { fprintf(stderr, "usage: explore P RES CFL PPC VARIANT [verbose]\n"); return 2; }
    vcfg c = val_cfg(atoi(argv[2]), (float)atof(argv[3]), atoi(argv[4]), 2, atoi(argv[5]));
    c.verbose = argc > 6;
    vres (*f[])(vcfg) = {0, p1_free_fall, p2_hydrostatic, p3_dam_break, p4_bar, p5_sand, p6_disks};
    vres r = f[atoi(argv[1])](c);
    printf("P%s res %d cfl %g ppc %d var %d: ok %d value %.6g exact %.6g err %.4g aux %.4g %.4g %.4g %.4g wall %.2fs substeps %lld particles %d\n",
           argv[1], c.res, c.cfl, c.ppc, c.variant, r.ok, r.value, r.exact, r.err, r.aux[0], r.aux[1], r.aux[2], r.aux[3],
           r.wall, r.substeps, r.particles);
    return 0;
}
