"""mpm - Python bindings for libmpm, a 2D MLS-MPM physics library.

Two layers, as in pymunk:

* ``mpm._mpm_cffi`` - the raw cffi module (``ffi``, ``lib``), compiled in
  out-of-line API mode from libmpm's public header ``mpm.h`` and its C sources.
  Every ``mpm_*`` function, struct and constant of the header is there as is.
* ``mpm`` - a thin Pythonic layer: :class:`World`, :class:`Material`, numpy
  arrays in and out, exceptions instead of status codes.  It is split by
  concept, and this module re-exports the public names of each:

  - ``mpm.errors``: :class:`MpmError` and one subclass per negative status,
    :class:`Status`;
  - ``mpm.masks``: material ids (:data:`WATER`, ...), :class:`Mask`,
    :class:`SolidMask`, :func:`mask`, :func:`solid_mask`;
  - ``mpm.materials``: :class:`Model`, :class:`Material`;
  - ``mpm.world``: :class:`World`, :class:`Boundary`, :class:`Stats`;
  - ``mpm.view``: the RGB rendering behind :meth:`World.image` and its colours.

``python -m mpm`` runs a small demo scene (``mpm.demo``): in a matplotlib
window, or written to a PNG or GIF with ``--out``.

Units are SI: metres, seconds, kilograms (per metre of depth), pascals.  The
domain is ``[0, width*cell_size] x [0, height*cell_size]`` with y up; the
outermost ring of cells is always solid.

Quick start::

    import mpm
    with mpm.World(grid=(64, 64), cell_size=1 / 64) as world:
        world.add_rect(0.1, 0.1, 0.4, 0.6, material=mpm.WATER)
        for _ in range(100):
            world.step(1 / 600)
        xy = world.positions()          # (N, 2) float32 copy

Threads: every call into C releases the GIL (cffi does this for every
function called through ``lib``), so :meth:`World.step` lets other Python
threads - a GUI, say - run meanwhile.  A world may only be used by one thread
at a time in C; each :class:`World` therefore holds a lock around its C calls,
so a second thread calling into the *same* world waits until the step ends
instead of racing it.  Different worlds run fully in parallel.
"""
from __future__ import annotations

from ._checks import ArrayLike, Number  # noqa: F401  (type aliases of the signatures)
from ._mpm_cffi import ffi, lib
from .errors import (CapacityError, InvalidArgumentError, MaterialError, MpmError, NullArgumentError,
                     OutOfDomainError, OutOfMemoryError, SimulationUnstable, Status, StepStopped, _error_for)  # noqa: F401
from .masks import (ALL, JELLY, MASK_ALL, MAX_MATERIALS, SAND, SNOW, SOLID_ANY, SOLID_BORDER, WATER, Mask,
                    MaskLike, MaterialId, SolidMask, WhereLike, mask, solid_mask)  # noqa: F401
from .materials import Material, Model
from .world import Boundary, Stats, World
from . import view  # noqa: F401  (mpm.view.image, mpm.view.COLOURS)

__all__ = [
    "World",
    "Material",
    "Stats",
    "Model",
    "Boundary",
    "Status",
    "mask",
    "solid_mask",
    "Mask",
    "SolidMask",
    "MaterialId",
    "ALL",
    "version",
    "WATER",
    "SAND",
    "JELLY",
    "SNOW",
    "MAX_MATERIALS",
    "MASK_ALL",
    "SOLID_BORDER",
    "SOLID_ANY",
    "MpmError",
    "NullArgumentError",
    "InvalidArgumentError",
    "OutOfDomainError",
    "CapacityError",
    "MaterialError",
    "OutOfMemoryError",
    "SimulationUnstable",
    "StepStopped",
]


#: Library version "major.minor.patch", from ``mpm_version()``.
version: str = ffi.string(lib.mpm_version()).decode("ascii")
__version__ = version

#: The destructor a new World hands to ffi.gc (read from here at creation).
_WORLD_DESTROY = lib.mpm_world_destroy
