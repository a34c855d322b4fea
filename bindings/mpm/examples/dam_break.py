#!/usr/bin/env python3
"""Dam break from Python: a water column, a sand pile and a rock step.

Runs the scene with the ``mpm`` bindings and writes a PNG contact sheet of a
few moments (numpy only: the PNG is encoded with zlib + struct).

    python -m mpm.examples.dam_break              # writes dam_break.png
    python -m mpm.examples.dam_break --out /tmp/d.png --seconds 2 --frames 6

It ships in the package (``mpm/examples/dam_break.py``); in the repository,
``python examples/dam_break.py`` runs the same file.  Install the bindings
first: ``make python`` (project venv) or ``pip install ./bindings``.
"""
from __future__ import annotations

import argparse
import struct
import sys
import time
import zlib

import numpy as np

import mpm

ROCK = 7  # solid tag of the rock step
COLOURS = {  # material id -> RGB
    mpm.WATER: (40, 110, 230),
    mpm.SAND: (225, 185, 95),
    mpm.JELLY: (220, 70, 140),
    mpm.SNOW: (240, 240, 250),
}
BACKGROUND = (18, 20, 28)
SOLID = (95, 90, 85)


def build_world(threads: int = 0) -> mpm.World:
    """A 2.5 m x 1.5 m tank (160 x 96 cells of 1/64 m)."""
    world = mpm.World(grid=(160, 96), cell_size=1 / 64, capacity=60000, threads=threads, friction=0.3)
    world.set_solid_rect(1.15, 0.0, 1.45, 0.28, tag=ROCK)                 # rock step in the middle
    world.add_rect(0.05, 0.05, 0.6, 1.0, material=mpm.WATER, seed=1)     # water column on the left
    world.add_circle(2.1, 0.0, 0.4, material=mpm.SAND, seed=2)           # sand pile on the right floor
    world.add_rect(1.2, 0.3, 1.4, 0.45, material=mpm.JELLY, seed=3)      # a jelly block on the rock
    return world


def render(world: mpm.World, scale: int = 3) -> np.ndarray:
    """Rasterise the world into an (H, W, 3) uint8 image, y up (row 0 of the image = top)."""
    w, h = world.grid
    img = np.empty((h * scale, w * scale, 3), np.uint8)
    img[:] = BACKGROUND
    solid = np.repeat(np.repeat(world.solid_map != 0, scale, axis=0), scale, axis=1)
    img[solid] = SOLID
    xy = world.positions()
    mats = world.materials()
    px = np.clip((xy[:, 0] / world.cell_size * scale).astype(int), 0, w * scale - 1)
    py = np.clip((xy[:, 1] / world.cell_size * scale).astype(int), 0, h * scale - 1)
    for mid, rgb in COLOURS.items():
        sel = mats == mid
        for dx in (0, 1):  # 2x2 pixel dots
            for dy in (0, 1):
                img[np.clip(py[sel] + dy, 0, h * scale - 1), np.clip(px[sel] + dx, 0, w * scale - 1)] = rgb
    return img[::-1]  # the simulation's row 0 is the bottom


def write_png(path: str, rgb: np.ndarray) -> None:
    """Write an (H, W, 3) uint8 array as an 8-bit RGB PNG."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w, _ = rgb.shape
    raw = np.concatenate([np.zeros((h, 1), np.uint8), rgb.reshape(h, w * 3)], axis=1)  # filter 0 per row

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)))
        f.write(chunk(b"IEND", b""))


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
                frames.append(render(world))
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
    write_png(args.out, sheet)
    print("wrote %s (%dx%d, %d frames)" % (args.out, sheet.shape[1], sheet.shape[0], len(frames)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
