"""The demo scene of ``python -m mpm``: water, sand, jelly and snow around a rock step.

    python -m mpm                          # a matplotlib window (needs a display)
    python -m mpm --out demo.png           # the scene after --seconds, as a PNG
    python -m mpm --out demo.gif           # the first --seconds as an animated GIF

PNG and GIF files are written by Pillow (a dependency of the package); the
window needs matplotlib (``pip install './bindings[view]'``).  The world is
drawn by :meth:`mpm.World.image`.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from typing import List, Optional

from .masks import JELLY, SAND, SNOW, WATER
from .world import World

#: Grid of the demo scene, cells (1/64 m each: 2 m x 1.25 m).
GRID = (128, 80)
ROCK = 1  # solid tag of the rock step
_NEEDS_MPL = ("python -m mpm needs matplotlib to show the demo in a window: pip install './bindings[view]' "
              "(or matplotlib), or write a file with --out demo.png")


def build_world(threads: int = 0) -> World:
    """The demo scene: a water column, a rock step with a jelly block on it, a sand pile and a snowball."""
    world = World(grid=GRID, cell_size=1 / 64, capacity=40000, threads=threads, friction=0.3)
    world.set_solid_rect(0.9, 0.0, 1.1, 0.25, tag=ROCK)
    world.add_rect(0.05, 0.05, 0.5, 0.9, material=WATER, seed=1)
    world.add_rect(0.92, 0.27, 1.08, 0.42, material=JELLY, seed=2)
    world.add_circle(1.7, 0.0, 0.3, material=SAND, seed=3)
    world.add_circle(1.35, 0.9, 0.12, material=SNOW, seed=4)
    return world


def _display_available() -> bool:
    """Whether a window can open: on X11/Wayland systems only with $DISPLAY or $WAYLAND_DISPLAY."""
    if sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def _write(path: str, world: World, args: argparse.Namespace) -> int:
    dt = 1.0 / args.fps
    steps = int(round(args.seconds * args.fps))
    t0 = time.perf_counter()
    from PIL import Image

    if path.lower().endswith(".gif"):
        frames = [Image.fromarray(world.image(args.scale))]
        for _ in range(steps):
            world.step(dt)
            frames.append(Image.fromarray(world.image(args.scale)))
        frames[0].save(path, save_all=True, append_images=frames[1:], duration=max(int(round(1000 * dt)), 20),
                       loop=0)
        what = "%d frames" % len(frames)
    else:
        for _ in range(steps):
            world.step(dt)
        Image.fromarray(world.image(args.scale)).save(path)
        what = "t = %.2f s" % world.time
    h, w = GRID[1] * args.scale, GRID[0] * args.scale
    print("wrote %s (%dx%d, %s, %d particles, %.1f s)" % (path, w, h, what, len(world), time.perf_counter() - t0))
    return 0


def _show(world: World, args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    if plt.get_backend().lower() in ("agg", "pdf", "ps", "svg", "pgf", "cairo", "template"):
        print("python -m mpm: matplotlib's backend %r cannot open a window (matplotlib found no GUI "
              "toolkit: install tkinter, e.g. python3-tk on Debian, or PyQt, or set MPLBACKEND); "
              "write a file instead: python -m mpm --out demo.png" % plt.get_backend(), file=sys.stderr)
        return 2
    fig, ax = plt.subplots(figsize=(GRID[0] * args.scale / 100, GRID[1] * args.scale / 100 + 0.4))
    ax.set_axis_off()
    shown = ax.imshow(world.image(args.scale), interpolation="nearest")
    title = ax.set_title("libmpm demo: t = 0.00 s")
    dt = 1.0 / args.fps
    shown_frames = [0]

    def update(_frame: int):
        world.step(dt)
        shown.set_data(world.image(args.scale))
        title.set_text("libmpm demo: t = %.2f s, %d particles" % (world.time, len(world)))
        shown_frames[0] += 1
        if args.frames and shown_frames[0] >= args.frames:
            plt.close(fig)
        return shown, title

    fig.mpm_animation = FuncAnimation(fig, update, interval=1000 * dt, cache_frame_data=False)  # kept alive
    plt.show()
    print("showed %d frames in a %s window (t = %.2f s)" % (shown_frames[0], plt.get_backend(), world.time))
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mpm", description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the demo to this .png (the last frame) or .gif (every frame) "
                    "instead of showing it in a window")
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated time written to --out (default: %(default)s)")
    ap.add_argument("--fps", type=float, default=30.0, help="frames per simulated second (default: %(default)s)")
    ap.add_argument("--scale", type=int, default=4, help="pixels per cell edge, 1..64 (default: %(default)s)")
    ap.add_argument("--frames", type=int, default=0,
                    help="close the window after this many frames (default: 0, run until it is closed)")
    ap.add_argument("--threads", type=int, default=0, help="OpenMP threads, 0 = default")
    args = ap.parse_args(argv)
    if not (args.seconds >= 0 and args.fps > 0 and 1 <= args.scale <= 64 and args.frames >= 0):
        ap.error("need --seconds >= 0, --fps > 0, --scale in 1..64 and --frames >= 0")
    if args.out is None and not _display_available():
        print("python -m mpm: no display ($DISPLAY and $WAYLAND_DISPLAY are unset), so no window; "
              "write a file instead: python -m mpm --out demo.png (or demo.gif)", file=sys.stderr)
        return 2
    if args.out is None:
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            print(_NEEDS_MPL, file=sys.stderr)
            return 2
    with build_world(args.threads) as world:
        return _write(args.out, world, args) if args.out else _show(world, args)


if __name__ == "__main__":
    sys.exit(main())
