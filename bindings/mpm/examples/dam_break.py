#!/usr/bin/env python3
"""Dam break from Python: a water column, a sand pile and a rock step.

Runs the scene with the ``mpm`` bindings and writes a PNG contact sheet of a
few moments: each picture is ``World.image()``, the sheet is written by
matplotlib (``matplotlib.image.imsave``; ``pip install './bindings[view]'``).

    python -m mpm.examples.dam_break              # writes dam_break.png
    python -m mpm.examples.dam_break --out /tmp/d.png --seconds 2 --frames 6

It ships in the package (``mpm/examples/dam_break.py``); in the repository,
``python examples/dam_break.py`` runs the same file.  Install the bindings
first: ``make python`` (project venv) or ``pip install ./bindings``.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import mpm

ROCK = 7  # solid tag of the rock step


def build_world(threads: int = 0) -> mpm.World:
    """A 2.5 m x 1.5 m tank (160 x 96 cells of 1/64 m)."""
    world = mpm.World(grid=(160, 96), cell_size=1 / 64, capacity=60000, threads=threads, friction=0.3)
    world.set_solid_rect(1.15, 0.0, 1.45, 0.28, tag=ROCK)                 # rock step in the middle
    world.add_rect(0.05, 0.05, 0.6, 1.0, material=mpm.WATER, seed=1)     # water column on the left
    world.add_circle(2.1, 0.0, 0.4, material=mpm.SAND, seed=2)           # sand pile on the right floor
    world.add_rect(1.2, 0.3, 1.4, 0.45, material=mpm.JELLY, seed=3)      # a jelly block on the rock
    return world


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="dam_break.png", help="PNG to write (default: %(default)s)")
    ap.add_argument("--seconds", type=float, default=1.5, help="simulated time (default: %(default)s)")
    ap.add_argument("--frames", type=int, default=4, help="pictures in the sheet, first at t=0 (default: %(default)s)")
    ap.add_argument("--fps", type=float, default=60.0, help="steps per simulated second (default: %(default)s)")
    ap.add_argument("--threads", type=int, default=0, help="OpenMP threads, 0 = default")
    args = ap.parse_args(argv)
    if args.frames < 1 or args.seconds < 0 or args.fps <= 0:
        ap.error("need --frames >= 1, --seconds >= 0, --fps > 0")

    try:
        import matplotlib.image
    except ImportError:
        print("dam_break writes its PNG with matplotlib: pip install './bindings[view]' (or matplotlib)",
              file=sys.stderr)
        return 2

    with build_world(args.threads) as world:
        print("mpm %s: %d particles (%d water, %d sand, %d jelly)" % (
            mpm.version, len(world), world.count(mpm.mask(mpm.WATER)),
            world.count(mpm.mask(mpm.SAND)), world.count(mpm.mask(mpm.JELLY))))
        dt = 1.0 / args.fps
        steps = int(round(args.seconds * args.fps))
        shots = sorted({round(i * steps / max(args.frames - 1, 1)) for i in range(args.frames)})
        frames = []
        t0 = time.perf_counter()
        substeps = 0
        for k in range(steps + 1):
            if k in shots:
                frames.append(world.image(scale=3))
            if k < steps:
                substeps += world.step(dt)
        s = world.stats
        print("t = %.2f s in %d substeps, %.1f s wall; kinetic energy %.3g J/m, max speed %.2f m/s" % (
            s.time, substeps, time.perf_counter() - t0, s.kinetic_energy, s.max_speed))

    cols = 2 if len(frames) > 1 else 1
    rows = -(-len(frames) // cols)
    fh, fw, _ = frames[0].shape
    gap = 6
    sheet = np.full((rows * fh + (rows - 1) * gap, cols * fw + (cols - 1) * gap, 3), 255, np.uint8)
    for i, img in enumerate(frames):
        r, c = divmod(i, cols)
        sheet[r * (fh + gap): r * (fh + gap) + fh, c * (fw + gap): c * (fw + gap) + fw] = img
    matplotlib.image.imsave(args.out, sheet)
    print("wrote %s (%dx%d, %d frames)" % (args.out, sheet.shape[1], sheet.shape[0], len(frames)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
