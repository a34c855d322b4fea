"""Draw the accuracy plots docs/accuracy/*.png from the CSVs next to them.

The CSVs are written by ``make bench-accuracy`` (validation/bench_accuracy.c):
one row per configuration, columns as in its header (sweep, res, cfl, ppc, err,
aux0-aux3, wall_median_s, code, ...); the dam break's front Z(T) is
docs/accuracy/dam_break_fronts.csv. Plots, as docs/ACCURACY.md describes them:
error against wall time on log-log axes, one colour per sweep through the base
configuration, the Pareto front (libmpm's runs) as a black staircase with rings.

    make plots                         # every problem (uses the project venv)
    make plots ONLY=dam_break          # one problem
    .venv/bin/python validation/plot.py [--dir docs/accuracy] [problem ...]
"""

import argparse
import csv
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

WALL = "wall time (s), median of the repeated runs"
# problem: (title, y label)
PROBLEMS = {
    "free_fall": ("1. Free fall: error of the displacement vs the closed form", "relative error (dimensionless)"),
    "hydrostatic": ("2. Hydrostatic column: base pressure vs rho g H", "relative error of p_base (dimensionless)"),
    "dam_break": ("3. Dam break: front Z(T) vs Martin & Moyce (1952), T in [1, 3.5]",
                  "max relative error of Z (dimensionless)"),
    "bar": ("4. Elastic bar, fixed-free: period vs 4L/c", "relative error of the period (dimensionless)"),
    "sand": ("5. Sand pile, slow pour: |angle of repose - friction angle|", "error (degrees)"),
    "disks": ("6. Colliding jelly disks: momentum drift", "max |total momentum| / |one disk's momentum|"),
    "collapse": ("7. Granular column collapse: runout against aspect ratio", "runout (Lf - L0) / L0"),
}
# (sweep, code, swept column, colour, part of the Pareto front, label)
SWEEPS = [("res", "libmpm", "res", "#d62728", True, "resolution sweep"),
          ("cfl", "libmpm", "cfl", "#1f77b4", True, "CFL sweep"),
          ("ppc", "libmpm", "ppc", "#2ca02c", True, "particles-per-cell sweep")]
DAM_SWEEPS = [("res", "libmpm", "res", "#d62728", True, "libmpm: resolution"),
              ("cfl", "libmpm", "cfl", "#1f77b4", True, "libmpm: CFL"),
              ("ppc", "libmpm", "ppc", "#2ca02c", True, "libmpm: particles per cell"),
              ("j1", "libmpm", "res", "#ff7f0e", True, "libmpm released at J = 1: resolution"),
              ("taichi", "taichi", "res", "#9467bd", False, "Taichi mpm88 (peer): resolution")]


def num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def positive(x, y):
    return math.isfinite(x) and math.isfinite(y) and x > 0 and y > 0


def sweep_points(rows, sweep, code, key, ycol):
    """The runs of one sweep of one code, ordered by the swept parameter; a CFL or
    ppc sweep includes its base configuration (the resolution-sweep run of the
    same code at the sweep's resolution)."""
    mine = [r for r in rows if r["sweep"] == sweep and r.get("code", "libmpm") == code]
    if not mine:
        return []
    base_res = mine[0]["res"]
    pts = [r for r in rows if r in mine or (key != "res" and r["sweep"] == "res"
                                            and r.get("code", "libmpm") == code and r["res"] == base_res)]
    pts.sort(key=lambda r: num(r[key]))
    return [(num(r["wall_median_s"]), num(r[ycol])) for r in pts]


def pareto(points):
    """The points no other point beats in both wall time and error, by wall time."""
    pts = sorted({p for p in points if positive(*p)})
    return [p for p in pts
            if not any((q[0] <= p[0] and q[1] < p[1]) or (q[0] < p[0] and q[1] <= p[1]) for q in pts)]


def minor_labels(lo, hi):
    """Labels for a log axis's minor ticks: all of them on less than a decade,
    2 and 5 on up to three decades, none beyond."""
    span = math.log10(hi / lo)
    keep = range(2, 10) if span < 1 else (2, 5) if span < 3 else ()
    return FuncFormatter(lambda v, _: f"{v:.3g}" if round(v / 10 ** math.floor(math.log10(v) + 1e-9)) in keep else "")


def loglog(out, title, ylabel, rows, sweeps, ycol="err", front_label="Pareto front (libmpm runs)"):
    fig, ax = plt.subplots(figsize=(8.4, 5.0), dpi=110)
    front = []
    for sweep, code, key, colour, on_front, label in sweeps:
        pts = sweep_points(rows, sweep, code, key, ycol)
        if not pts:
            continue
        xs = [x if positive(x, y) else math.nan for x, y in pts]
        ys = [y if positive(x, y) else math.nan for x, y in pts]
        ax.plot(xs, ys, "o-", color=colour, lw=1.2, ms=5, label=label)
        if on_front:
            front += pts
    f = pareto(front)
    if f:
        ax.step([p[0] for p in f], [p[1] for p in f], where="post", color="#222222", lw=1, zorder=1)
        ax.plot([p[0] for p in f], [p[1] for p in f], "o", ms=12, mfc="none", mec="black", mew=1.5,
                label=front_label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))  # 0.2, 1e-06
        axis.set_minor_formatter(minor_labels(*lim))
    ax.set_xlabel(WALL)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=11)
    ax.grid(True, which="major", color="#bbbbbb", lw=0.6)
    ax.grid(True, which="minor", color="#eeeeee", lw=0.5)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, frameon=False)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)


def front_plot(out, fronts_csv, data_csv):
    """Z(T): the data at its own points, libmpm's test configuration and the
    Taichi peer at each resolution of the fronts CSV."""
    rows = read_csv(fronts_csv)
    T = [num(r["T"]) for r in rows]
    fig, ax = plt.subplots(figsize=(8.4, 5.0), dpi=110)
    with open(data_csv) as f:
        data = [r for r in csv.DictReader(line for line in f if not line.startswith("#"))]
    ax.plot([num(r["T"]) for r in data], [num(r["Z"]) for r in data], "o", ms=8, mfc="none", mec="black", mew=1.5,
            label="Martin & Moyce (1952), experiment")
    reds, blues = ["#fc9272", "#ef3b2c", "#99000d"], ["#9ecae1", "#4292c6", "#08306b"]
    seen = {"libmpm": 0, "taichi": 0}
    for c in (rows[0] if rows else []):
        m = re.fullmatch(r"(libmpm|taichi)(\d+)", c)  # columns libmpm12, ..., taichi48
        if not m:
            continue
        code, res = m.groups()
        k = seen[code] % 3
        seen[code] += 1
        ys = [num(r[c]) for r in rows]
        if not any(math.isfinite(y) for y in ys):
            continue
        if code == "libmpm":
            ax.plot(T, ys, "-", color=reds[k], lw=1.4, label=f"libmpm (test configuration), {res} cells over a")
        else:
            ax.plot(T, ys, "--", color=blues[k], lw=1.4, label=f"Taichi mpm88 (peer), {res} cells over a")
    ax.set_xlim(0.0, 3.6)
    ax.set_ylim(0.5, 5.0)
    ax.set_xlabel("T = t sqrt(2g/a) (dimensionless time)")
    ax.set_ylabel("Z = x_front / a (dimensionless)")
    ax.set_title("3. Dam break: front position Z against time T", fontsize=11)
    ax.grid(True, color="#dddddd", lw=0.6)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, frameon=False)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)


def lube(a):
    return min(1.2 * a, 1.9 * a ** (2 / 3))


def lajeunesse(a):
    return min(1.8 * a, 2.3 * a ** (2 / 3))


def collapse_plots(d):
    """The column collapse: runout against a (log-log) with both laws and the
    band, per resolution and start; the deposits h(x) at the sweep's resolution."""
    rows = read_csv(os.path.join(d, "collapse.csv"))
    out = os.path.join(d, "collapse.png")
    fig, ax = plt.subplots(figsize=(8.4, 5.4), dpi=110)
    import numpy as np  # noqa: E402 (matplotlib's dependency)
    a = np.geomspace(0.4, 10, 200)
    lo, hi = [0.8 * lube(x) for x in a], [1.2 * lajeunesse(x) for x in a]
    ax.fill_between(a, lo, hi, color="#dddddd", label="band [0.8 Lube, 1.2 Lajeunesse]")
    ax.plot(a, [lube(x) for x in a], "k-", lw=1.3, label="Lube et al. 2005: 1.2 a, 1.9 a^(2/3)")
    ax.plot(a, [lajeunesse(x) for x in a], "k--", lw=1.3, label="Lajeunesse et al. 2005: 1.8 a, 2.3 a^(2/3)")
    res = sorted({int(r["res"]) for r in rows if r["start"] == "rest"})
    shades = ["#fcbba1", "#fb6a4a", "#cb181d", "#67000d"]
    for k, rr in enumerate(res):
        pts = sorted((num(r["aspect"]), num(r["runout"])) for r in rows if r["start"] == "rest" and int(r["res"]) == rr)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=shades[k % 4], ms=5, lw=1.2,
                label=f"libmpm sand, from rest, {rr} cells over L0")
    for start, style, colour, what in (("lithostatic", "s:", "#2171b5", "libmpm sand, from lithostatic stress"),
                                       ("rate-indep.", "^--", "#6a51a3", "rate-independent sand (friction_delta 0)")):
        sel = [r for r in rows if r["start"] == start]
        pts = sorted((num(r["aspect"]), num(r["runout"])) for r in sel)
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style, color=colour, ms=6, mfc="none", lw=1.2,
                    label=f"{what}, {sel[0]['res']} cells over L0")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("aspect ratio a = H0 / L0")
    ax.set_ylabel("runout (Lf - L0) / L0")
    ax.set_title("7. Granular column collapse: runout against aspect ratio", fontsize=11)
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:.3g}"))
        axis.set_minor_formatter(FuncFormatter(lambda v, _: f"{v:.3g}" if round(v / 10 ** math.floor(math.log10(v) + 1e-9)) in (2, 5) else ""))
    ax.grid(True, which="major", color="#bbbbbb", lw=0.6)
    ax.grid(True, which="minor", color="#eeeeee", lw=0.5)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, frameon=False)
    fig.savefig(out, bbox_inches="tight")
    plt.close(fig)
    prof = read_csv(os.path.join(d, "collapse_profiles.csv"))
    pout = os.path.join(d, "collapse_profiles.png")
    fig, ax = plt.subplots(figsize=(9.0, 4.6), dpi=110)
    cols = [c for c in prof[0] if c.startswith("a")]
    cmap = plt.get_cmap("viridis")
    xs = [num(r["x_over_L0"]) for r in prof]
    for k, c in enumerate(cols):
        ys = [num(r[c]) for r in prof]
        last = max((i for i, y in enumerate(ys) if y > 0), default=0)
        ax.plot(xs[:last + 2], ys[:last + 2], "-", color=cmap(k / max(1, len(cols) - 1)), lw=1.4, label=f"a = {c[1:]}")
    ax.set_xlabel("x / L0 (from the wall)")
    ax.set_ylabel("deposit thickness h / L0")
    ax.set_title("7. Granular column collapse: final deposits (from rest, the sweep's resolution)", fontsize=11)
    ax.grid(True, color="#dddddd", lw=0.6)
    ax.legend(loc="upper right", fontsize=9, frameon=False)
    fig.savefig(pout, bbox_inches="tight")
    plt.close(fig)
    return [out, pout]


def plot_problem(name, d, data_csv):
    if name == "collapse":
        return collapse_plots(d)
    rows = read_csv(os.path.join(d, name + ".csv"))
    title, ylabel = PROBLEMS[name]
    out = os.path.join(d, name + ".png")
    if name != "dam_break":
        loglog(out, title, ylabel, rows, SWEEPS)
        return [out]
    loglog(out, title, ylabel, rows, DAM_SWEEPS)
    # the difference to the finest run of the same code and start; its front is
    # over the test configuration's sweeps only (the J = 1 runs have their own reference)
    self_out = os.path.join(d, "dam_break_self.png")
    loglog(self_out, "3. Dam break: difference of Z to the 48-cell run of the same code and start",
           "max relative difference of Z (dimensionless)", rows,
           [(sw, code, key, colour, front and sw != "j1", label) for sw, code, key, colour, front, label in DAM_SWEEPS],
           ycol="diff_vs_finest_same_code", front_label="Pareto front (libmpm test configuration)")
    front_out = os.path.join(d, "dam_break_front.png")
    front_plot(front_out, os.path.join(d, "dam_break_fronts.csv"), data_csv)
    return [out, self_out, front_out]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("problems", nargs="*", help=f"any of {', '.join(PROBLEMS)} (default: all)")
    ap.add_argument("--dir", default="docs/accuracy", help="where the CSVs are and the PNGs go (default: %(default)s)")
    ap.add_argument("--data", default=os.environ.get("MM_DATA", "validation/data/martin_moyce_1952.csv"),
                    help="Martin & Moyce's front data (default: %(default)s)")
    args = ap.parse_args()
    bad = [p for p in args.problems if p not in PROBLEMS]
    if bad:
        ap.error(f"unknown problem {', '.join(bad)}")
    for name in args.problems or PROBLEMS:
        for out in plot_problem(name, args.dir, args.data):
            print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
