"""The :class:`World` (an ``mpmWorld``), its :class:`Boundary` condition and its :class:`Stats`."""
from __future__ import annotations

import dataclasses
import enum
import operator
import os
import sys
import threading
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ._checks import (_INT_MAX, _INT_MIN, _U32_MAX, ArrayLike, _f32_shortest, _finite, _integer, _points,
                      _positive, _real)
from ._mpm_cffi import ffi, lib
from .errors import InvalidArgumentError, MaterialError, NullArgumentError, StepStopped, _error_for, _status_name
from .masks import (MASK_ALL, MAX_MATERIALS, SOLID_ANY, SOLID_BORDER, WATER, MaskLike, WhereLike, _as_where,
                    _mask, _material_id)
from .materials import Material
from . import view as _view


class Boundary(enum.IntEnum):
    """Grid boundary condition at solid cells (``mpmBoundary``)."""

    SLIP = lib.MPM_BOUNDARY_SLIP
    STICKY = lib.MPM_BOUNDARY_STICKY
    SEPARATE = lib.MPM_BOUNDARY_SEPARATE


@dataclasses.dataclass(frozen=True)
class Stats:
    """World statistics (``mpmStats``), refreshed by every call that changes particles."""

    particle_count: int  #: particles in the world
    substeps: int  #: substeps taken by the last step
    total_substeps: int  #: substeps since creation
    time: float  #: simulated time since creation, s
    last_substep: float  #: size of the last substep, s
    max_speed: float  #: largest particle speed, m/s
    kinetic_energy: float  #: sum of m v^2 / 2, J per metre of depth
    total_mass: float  #: sum of particle masses, kg per metre of depth
    min_j: float  #: smallest volume ratio J
    max_j: float  #: largest volume ratio J
    awake_count: int  #: particles the step moves
    sleeping_count: int  #: particles in sleeping blocks, at rest until woken


_D = lib.mpm_world_default()


def _destructor():
    """The destructor handed to ffi.gc: ``mpm._WORLD_DESTROY``, looked up on the
    package at creation (so a test can spy on it) and bound to the world, so it
    survives interpreter shutdown."""
    pkg = sys.modules.get(__package__)
    return getattr(pkg, "_WORLD_DESTROY", lib.mpm_world_destroy)


_BOUNDARY_NAMES = {b.name.lower(): b for b in Boundary}


def _boundary(value: Union[str, int, Boundary]) -> Boundary:
    if isinstance(value, str):
        try:
            return _BOUNDARY_NAMES[value.lower()]
        except KeyError:
            raise InvalidArgumentError(
                "boundary must be one of %s, got %r" % (sorted(_BOUNDARY_NAMES), value)
            ) from None
    try:
        return Boundary(operator.index(value))
    except (TypeError, ValueError):
        raise InvalidArgumentError("unknown boundary %r" % (value,)) from None


class World:
    """A 2D MLS-MPM world (an ``mpmWorld``), freed when garbage collected or closed.

    Every keyword default mirrors ``mpm_world_default()`` (the defaults shown
    in the signature are read from C when the module is imported).

    Args:
        grid: ``(width, height)`` in cells (each >= 8), or one int for a square grid.
        cell_size: cell edge dx in metres (> 0).  The domain is
            ``grid[0]*cell_size`` by ``grid[1]*cell_size`` metres.
        gravity: ``(gx, gy)`` in m/s^2.
        capacity: most particles the world can hold (> 0).
        cfl: CFL number in (0, 1].
        max_substep: upper bound on one substep, s (> 0).
        max_substeps: most substeps one :meth:`step` may take (> 0).
        threads: OpenMP threads for this world (0 = OpenMP default).
        boundary: ``'slip'``, ``'sticky'`` or ``'separate'`` (or a :class:`Boundary`).
        friction: Coulomb friction coefficient of the ``'separate'`` boundary (>= 0).
        seed: seed (uint32) of the jitter used by :meth:`add_rect` / :meth:`add_circle`.
        sleep: let blocks of matter at rest sleep (skip the step's work until
            something reaches them); ``False`` never.
        sleep_speed: m/s (>= 0): a block is at rest while its particles' speeds
            (and ``dx |C|``) stay below it; 0 = a tenth of a cell per second.
        sleep_time: s (> 0): how long a block and its neighbours must stay at
            rest before it sleeps.
        materials: the material table.  ``None`` keeps the default table
            (ids 0..3 = water, sand, jelly, snow).  A mapping ``{id: Material}``
            changes those slots of the default table; a sequence of up to
            :data:`MAX_MATERIALS` materials (``None`` = unused) replaces the
            whole table.

    Raises:
        InvalidArgumentError, MaterialError: when the definition is rejected;
            the message is ``mpm_world_def_check``'s reason (e.g. the grid
            limits).  TypeError for an argument of the wrong type.
        OutOfMemoryError: the world could not be allocated.

    Particle order: the library keeps particles sorted by spatial block, so
    :meth:`step` may permute them; rows of :meth:`positions`,
    :meth:`velocities`, :meth:`materials`, ... read between two steps line up
    with each other, but a row index is not a stable particle identity:
    :meth:`ids` is.

    Copies: ``copy.copy``, ``copy.deepcopy`` and pickle give an independent
    world through a snapshot of the whole state (:meth:`snapshot`), which
    steps bit-identically to the original; :meth:`save` and :meth:`load`
    keep one in a file.

    Use as a context manager to free the C world deterministically::

        with World() as w:
            ...
    """

    def __init__(
        self,
        grid: Union[int, Tuple[int, int]] = (_D.grid_width, _D.grid_height),
        cell_size: float = _f32_shortest(_D.cell_size),
        gravity: Tuple[float, float] = (_f32_shortest(_D.gravity[0]), _f32_shortest(_D.gravity[1])),
        capacity: int = _D.capacity,
        cfl: float = _f32_shortest(_D.cfl),
        max_substep: float = _f32_shortest(_D.max_substep),
        max_substeps: int = _D.max_substeps,
        threads: int = _D.threads,
        boundary: Union[str, Boundary] = Boundary(_D.boundary).name.lower(),
        friction: float = _f32_shortest(_D.friction),
        seed: int = _D.seed,
        materials: Union[None, Mapping[int, Optional[Material]], Sequence[Optional[Material]]] = None,
        sleep: bool = bool(_D.sleep),
        sleep_speed: float = _f32_shortest(_D.sleep_speed),
        sleep_time: float = _f32_shortest(_D.sleep_time),
    ) -> None:
        self._lock = threading.Lock()
        self._world = None
        d = ffi.new("mpmWorldDef *")
        d[0] = lib.mpm_world_default()
        if isinstance(grid, (tuple, list)):
            if len(grid) != 2:
                raise InvalidArgumentError("grid must be (width, height), got %r" % (grid,))
            gw, gh = grid
        else:
            gw = gh = grid
        # Python checks only types and what the C fields can hold; the ranges are
        # mpm_world_def_check's (below), so its reason is what the caller sees.
        d.grid_width = _integer("grid width", gw, _INT_MIN, _INT_MAX)
        d.grid_height = _integer("grid height", gh, _INT_MIN, _INT_MAX)
        d.cell_size = _real("cell_size", cell_size)
        if len(gravity) != 2:
            raise InvalidArgumentError("gravity must be (gx, gy), got %r" % (gravity,))
        d.gravity[0] = _real("gravity x", gravity[0])
        d.gravity[1] = _real("gravity y", gravity[1])
        d.capacity = _integer("capacity", capacity, _INT_MIN, _INT_MAX)
        d.cfl = _real("cfl", cfl)
        d.max_substep = _real("max_substep", max_substep)
        d.max_substeps = _integer("max_substeps", max_substeps, _INT_MIN, _INT_MAX)
        d.threads = _integer("threads", threads, _INT_MIN, _INT_MAX)
        d.boundary = int(_boundary(boundary))
        d.friction = _real("friction", friction)
        d.seed = _integer("seed", seed, 0, _U32_MAX)
        if not isinstance(sleep, (bool, int)) or isinstance(sleep, int) and sleep not in (0, 1):
            raise InvalidArgumentError("sleep must be True or False, got %r" % (sleep,))
        d.sleep = int(sleep)
        d.sleep_speed = _real("sleep_speed", sleep_speed)
        d.sleep_time = _real("sleep_time", sleep_time)
        if materials is not None:
            if isinstance(materials, Mapping):
                items = list(materials.items())
            else:
                table = list(materials)
                if len(table) > MAX_MATERIALS:
                    raise InvalidArgumentError(
                        "materials has %d entries; at most %d" % (len(table), MAX_MATERIALS)
                    )
                table += [None] * (MAX_MATERIALS - len(table))
                items = list(enumerate(table))
            for mid, mat in items:
                mid = _material_id(mid)
                mat = Material() if mat is None else mat
                if not isinstance(mat, Material):
                    raise TypeError("materials[%d] must be a Material or None, got %r" % (mid, mat))
                mat._fill_c(d.materials[mid])
        why = ffi.new("char[]", 256)
        rc = lib.mpm_world_def_check(d, why, len(why))
        if rc < 0:
            raise _error_for(rc, "invalid world definition: " + ffi.string(why).decode("utf-8", "replace"))
        out = ffi.new("mpmWorld **")
        rc = lib.mpm_world_create(d, out)
        if rc < 0:  # the definition passed the check: only an allocation can fail here
            raise _error_for(rc, "could not create the world (%s)" % _status_name(rc))
        self._world = ffi.gc(out[0], _destructor())
        self._def = ffi.new("mpmWorldDef *")
        self._check(lib.mpm_world_get_def(self._world, self._def))
        self._size = (int(self._def.grid_width), int(self._def.grid_height))

    # lifetime ------------------------------------------------------------------
    def close(self) -> None:
        """Free the C world now.  Safe to call twice; later calls on the world raise."""
        with self._lock:
            w, self._world = self._world, None
            if w is not None:
                ffi.release(w)  # runs mpm_world_destroy immediately

    @property
    def closed(self) -> bool:
        """True once :meth:`close` ran."""
        return self._world is None

    def __enter__(self) -> "World":
        self._ptr()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        if self._world is None:
            return "<mpm.World (closed)>"
        s = self.stats
        return "<mpm.World %dx%d cells of %g m, %d particles, t=%.6g s>" % (
            self._size[0], self._size[1], self._def.cell_size, s.particle_count, s.time)

    def __len__(self) -> int:
        return self.particle_count

    def __bool__(self) -> bool:
        # A world is a handle, not a container: truthy even when empty (or closed);
        # use len(world) for the particle count and world.closed for the state.
        return True

    # snapshots -----------------------------------------------------------------
    def snapshot(self) -> bytes:
        """The world's whole state as bytes (``mpm_world_snapshot``: versioned and
        checksummed, in this machine's byte order)."""
        with self._lock:
            w = self._ptr()
            n = lib.mpm_world_snapshot_size(w)
            buf = ffi.new("unsigned char[]", n)
            self._check(lib.mpm_world_snapshot(w, buf, n))
            return bytes(ffi.buffer(buf, n))

    @classmethod
    def from_snapshot(cls, data: bytes) -> "World":
        """A new world from :meth:`snapshot`'s bytes.

        Raises:
            InvalidArgumentError: the bytes are not a whole, valid snapshot.
            TypeError: ``data`` is not bytes-like.
        """
        view = memoryview(data).cast("B")
        out = ffi.new("mpmWorld **")
        rc = lib.mpm_world_create_from_snapshot(ffi.from_buffer(view), len(view), out)
        if rc < 0:
            raise _error_for(rc, "not a valid world snapshot (bad, truncated or from another format)"
                             if rc == lib.MPM_ERR_INVALID else "could not create the world (%s)" % _status_name(rc))
        self = cls.__new__(cls)
        self._lock = threading.Lock()
        self._world = ffi.gc(out[0], _destructor())
        self._def = ffi.new("mpmWorldDef *")
        self._check(lib.mpm_world_get_def(self._world, self._def))
        self._size = (int(self._def.grid_width), int(self._def.grid_height))
        return self

    def restore(self, data: bytes) -> None:
        """Replace this world's whole state by a snapshot's; on an error it is unchanged."""
        view = memoryview(data).cast("B")
        with self._lock:
            self._check(lib.mpm_world_restore(self._ptr(), ffi.from_buffer(view), len(view)))
            self._check(lib.mpm_world_get_def(self._world, self._def))
            self._size = (int(self._def.grid_width), int(self._def.grid_height))

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Write :meth:`snapshot` to a file."""
        data = self.snapshot()
        with open(path, "wb") as f:
            f.write(data)

    @classmethod
    def load(cls, path: Union[str, os.PathLike]) -> "World":
        """A world from a file :meth:`save` wrote."""
        with open(path, "rb") as f:
            return cls.from_snapshot(f.read())

    def __copy__(self) -> "World":
        # a copy of a handle must not share the C world (closing one would free
        # the other's): a copy is an independent world, as a deep copy is
        return World.from_snapshot(self.snapshot())

    def __deepcopy__(self, memo) -> "World":
        return World.from_snapshot(self.snapshot())

    def __reduce__(self):
        return (World.from_snapshot, (self.snapshot(),))

    # internals -------------------------------------------------------------------
    def _ptr(self):
        w = self._world
        if w is None:
            raise NullArgumentError("the world is closed")
        return w

    def _check(self, rc: int) -> int:
        """Raise the exception for a negative status (lock held by the caller)."""
        if rc < 0:
            msg = ffi.string(lib.mpm_world_last_error(self._world)).decode("utf-8", "replace")
            raise _error_for(rc, msg)
        return rc

    def _call(self, fn, *args) -> int:
        with self._lock:
            w = self._ptr()
            return self._check(fn(w, *args))

    # definition --------------------------------------------------------------------
    @property
    def grid(self) -> Tuple[int, int]:
        """``(width, height)`` in cells."""
        return self._size

    @property
    def width(self) -> int:
        """Grid width in cells."""
        return self._size[0]

    @property
    def height(self) -> int:
        """Grid height in cells."""
        return self._size[1]

    @property
    def cell_size(self) -> float:
        """Cell edge dx, metres."""
        return float(self._def.cell_size)

    @property
    def size(self) -> Tuple[float, float]:
        """Domain size ``(width*dx, height*dx)`` in metres."""
        dx = float(self._def.cell_size)
        return (self._size[0] * dx, self._size[1] * dx)

    @property
    def capacity(self) -> int:
        """Most particles the world can hold."""
        return int(self._def.capacity)

    @property
    def threads(self) -> int:
        """OpenMP threads of this world (0 = OpenMP default)."""
        return int(self._def.threads)

    @property
    def boundary(self) -> Boundary:
        """Boundary condition at solid cells."""
        return Boundary(self._def.boundary)

    def definition(self) -> dict:
        """The definition the world runs with (``mpm_world_get_def``) as a dict."""
        d = ffi.new("mpmWorldDef *")
        self._call(lib.mpm_world_get_def, d)
        return {
            "grid": (int(d.grid_width), int(d.grid_height)),
            "cell_size": float(d.cell_size),
            "gravity": (float(d.gravity[0]), float(d.gravity[1])),
            "capacity": int(d.capacity),
            "cfl": float(d.cfl),
            "max_substep": float(d.max_substep),
            "max_substeps": int(d.max_substeps),
            "threads": int(d.threads),
            "boundary": Boundary(d.boundary),
            "friction": float(d.friction),
            "seed": int(d.seed),
            "materials": [Material._from_c(d.materials[i]) for i in range(MAX_MATERIALS)],
            "sleep": bool(d.sleep),
            "sleep_speed": float(d.sleep_speed),
            "sleep_time": float(d.sleep_time),
        }

    @property
    def gravity(self) -> Tuple[float, float]:
        """Gravity ``(gx, gy)``, m/s^2 (settable)."""
        return self.definition()["gravity"]

    @gravity.setter
    def gravity(self, g: Tuple[float, float]) -> None:
        self.set_gravity(*g)

    def set_gravity(self, gx: float, gy: float) -> None:
        """Set gravity, m/s^2."""
        self._call(lib.mpm_world_set_gravity, _finite("gx", gx), _finite("gy", gy))

    @property
    def sleep(self) -> bool:
        """Whether blocks of matter at rest sleep (settable; turning it off wakes every block)."""
        return self.definition()["sleep"]

    @sleep.setter
    def sleep(self, on: bool) -> None:
        if not isinstance(on, (bool, int)) or on not in (0, 1):
            raise InvalidArgumentError("sleep must be True or False, got %r" % (on,))
        self._call(lib.mpm_world_set_sleep, int(on))

    @property
    def threads(self) -> int:
        """OpenMP threads of the world's steps, 0 = OpenMP default (settable; results do not depend on it)."""
        return self.definition()["threads"]

    @threads.setter
    def threads(self, n: int) -> None:
        self._call(lib.mpm_world_set_threads, _integer("threads", n, _INT_MIN, _INT_MAX))

    def material(self, material_id: int) -> Material:
        """The material in slot ``material_id``."""
        return self.definition()["materials"][_material_id(material_id)]

    def set_material(self, material_id: int, material: Material) -> None:
        """Replace the parameters of a material slot.  A slot in use by particles must keep its model."""
        mid = _material_id(material_id)
        if not isinstance(material, Material):
            raise TypeError("material must be a Material, got %r" % (material,))
        c = ffi.new("mpmMaterialDef *")
        material._fill_c(c)
        self._call(lib.mpm_world_set_material, mid, c)

    # simulation ----------------------------------------------------------------------
    #: seconds between the step's checks for Ctrl-C and calls of its progress callback
    PROGRESS_INTERVAL = 0.05

    def step(self, dt: float, progress: Optional[Any] = None) -> int:
        """Advance the world by ``dt`` seconds (> 0) in as many substeps as stability needs.

        The GIL is released while C runs, so other Python threads keep going.
        Between substeps, every :attr:`PROGRESS_INTERVAL` seconds, the step
        takes the GIL back for a moment: Ctrl-C (any signal handler's
        exception) then stops it after the substep under way and is raised
        here, and ``progress(done, total)`` is called with the simulated
        seconds so far and ``dt``; if it returns True the step stops there
        (:class:`StepStopped`). Either way the substeps taken are kept. The
        callback must not call this world.

        Returns:
            the number of substeps taken (0 for an empty world, which only
            advances its clock).

        Raises:
            InvalidArgumentError: ``dt`` is not finite and > 0.
            SimulationUnstable: the step could not keep the state finite.
            StepStopped: ``progress`` returned True.
            KeyboardInterrupt: Ctrl-C during the step (or what the callback raised).
        """
        t = _positive("dt", dt)
        raised = []

        def on_progress(user, done, total):
            if progress is not None and progress(done, total) is True:
                return 1
            return 0

        def on_error(exc_type, exc, tb):
            raised.append(exc if exc is not None else exc_type())
            return 1

        cb = ffi.callback("int(void *, double, double)", on_progress, onerror=on_error)
        with self._lock:
            rc = lib.mpm_world_step_with_progress(self._ptr(), t, cb, ffi.NULL, self.PROGRESS_INTERVAL)
            if raised:
                raise raised[0]
            return self._check(rc)

    def stable_substep(self) -> float:
        """Size of the next substep the stability bound allows, s."""
        with self._lock:
            return float(lib.mpm_world_stable_substep(self._ptr()))

    def state_hash(self) -> int:
        """64-bit FNV-1a hash of the particle state, for replays and determinism checks."""
        with self._lock:
            return int(lib.mpm_world_hash(self._ptr()))

    @property
    def stats(self) -> Stats:
        """A snapshot of the world statistics."""
        s = ffi.new("mpmStats *")
        self._call(lib.mpm_world_get_stats, s)
        return Stats(
            particle_count=int(s.particle_count),
            substeps=int(s.substeps),
            total_substeps=int(s.total_substeps),
            time=float(s.time),
            last_substep=float(s.last_substep),
            max_speed=float(s.max_speed),
            kinetic_energy=float(s.kinetic_energy),
            total_mass=float(s.total_mass),
            min_j=float(s.min_j),
            max_j=float(s.max_j),
            awake_count=int(s.awake_count),
            sleeping_count=int(s.sleeping_count),
        )

    @property
    def particle_count(self) -> int:
        """Particles in the world."""
        return self.stats.particle_count

    @property
    def time(self) -> float:
        """Simulated time since creation, s."""
        return self.stats.time

    @property
    def total_substeps(self) -> int:
        """Substeps taken since creation."""
        return self.stats.total_substeps

    @property
    def kinetic_energy(self) -> float:
        """Total translational kinetic energy, J per metre of depth."""
        return self.stats.kinetic_energy

    @property
    def total_mass(self) -> float:
        """Total particle mass, kg per metre of depth."""
        return self.stats.total_mass

    @property
    def max_speed(self) -> float:
        """Largest particle speed, m/s."""
        return self.stats.max_speed

    # particles ---------------------------------------------------------------------------
    def add_particles(
        self,
        xy: ArrayLike,
        velocities: Optional[ArrayLike] = None,
        material: Union[int, ArrayLike] = WATER,
        volume: Union[None, float, ArrayLike] = None,
    ) -> int:
        """Add particles at the rows of ``xy`` (shape (N, 2), metres).

        Args:
            xy: positions; any real dtype, converted to contiguous float32.
            velocities: (N, 2) velocities in m/s, or None for particles at rest.
            material: material id (0..15) of every added particle, or an
                (N,) array of integer ids, one per particle.
            volume: rest volume in m^2 (> 0) of every particle, or an (N,)
                array of them; None = one cell / 4.

        Returns:
            the number of particles added (N).  All or nothing: on error no
            particle is added.

        Raises:
            InvalidArgumentError: bad shape or non-finite values.
            OutOfDomainError: a point is outside the interior or in a solid cell.
            MaterialError: unknown or unset material.
            CapacityError: the world would exceed its capacity.
        """
        pts = _points("xy", xy)
        n = pts.shape[0]
        vel = None
        if velocities is not None:
            vel = _points("velocities", velocities)
            if vel.shape[0] != n:
                raise InvalidArgumentError(
                    "velocities has %d rows but xy has %d" % (vel.shape[0], n)
                )
        pxy = ffi.from_buffer("float[]", pts)
        pv = ffi.NULL if vel is None else ffi.from_buffer("float[]", vel)
        if np.ndim(material) > 0 or (volume is not None and np.ndim(volume) > 0):
            return self._add_each(n, pxy, pv, material, volume)
        mid = _material_id(material)
        if volume is None:
            return self._call(lib.mpm_particles_add, mid, n, pxy, pv)
        return self._call(lib.mpm_particles_add_with_volume, mid, n, pxy, pv, _positive("volume", volume))

    def _add_each(self, n, pxy, pv, material, volume) -> int:
        """add_particles with per-particle materials and/or volumes (``mpm_particles_add_each``)."""
        if np.ndim(material) == 0:
            mats = np.full(n, _material_id(material), dtype=np.uint8)
        else:
            m = np.asarray(material)
            if m.shape != (n,):
                raise InvalidArgumentError("material has shape %s, xy has %d rows" % (m.shape, n))
            if m.dtype.kind not in "iu" and not (m.dtype.kind == "b" and n == 0):
                raise TypeError("material must be integer ids, got dtype %s" % m.dtype)
            if n and (m.min() < 0 or m.max() >= MAX_MATERIALS):
                raise MaterialError("material ids must be in 0..%d (got %d..%d)" % (MAX_MATERIALS - 1, m.min(), m.max()),
                                    lib.MPM_ERR_MATERIAL)
            mats = np.ascontiguousarray(m, dtype=np.uint8)
        vols = None
        if volume is not None:
            v = np.asarray(volume, dtype=np.float64)
            v = np.full(n, float(v)) if v.ndim == 0 else v
            if v.shape != (n,):
                raise InvalidArgumentError("volume has shape %s, xy has %d rows" % (v.shape, n))
            vols = np.ascontiguousarray(v, dtype=np.float32)
        pm = ffi.from_buffer("uint8_t[]", mats)
        pvol = ffi.NULL if vols is None else ffi.from_buffer("float[]", vols)
        return self._call(lib.mpm_particles_add_each, n, pxy, pv, pm, pvol)

    def add_rect(
        self,
        x0: float,
        y0: float,
        x1: float,
        y1: float,
        material: int = WATER,
        per_cell: int = 4,
        velocity: Tuple[float, float] = (0.0, 0.0),
        seed: int = 0,
    ) -> int:
        """Fill ``[x0,x1] x [y0,y1]`` (metres) with ``per_cell`` (1..64) jittered particles per cell.

        Points in solid cells are skipped.  Returns the number of particles added.
        """
        return self._call(
            lib.mpm_particles_fill_rect,
            _material_id(material),
            _finite("x0", x0), _finite("y0", y0), _finite("x1", x1), _finite("y1", y1),
            _integer("per_cell", per_cell, 1, 64),
            _finite("vx", velocity[0]), _finite("vy", velocity[1]),
            _integer("seed", seed, 0, _U32_MAX),
        )

    def add_circle(
        self,
        cx: float,
        cy: float,
        r: float,
        material: int = WATER,
        per_cell: int = 4,
        velocity: Tuple[float, float] = (0.0, 0.0),
        seed: int = 0,
    ) -> int:
        """Fill the disk of centre ``(cx, cy)`` and radius ``r`` (metres) like :meth:`add_rect`."""
        return self._call(
            lib.mpm_particles_fill_circle,
            _material_id(material),
            _finite("cx", cx), _finite("cy", cy), _finite("r", r),
            _integer("per_cell", per_cell, 1, 64),
            _finite("vx", velocity[0]), _finite("vy", velocity[1]),
            _integer("seed", seed, 0, _U32_MAX),
        )

    def erase_circle(self, cx: float, cy: float, r: float, mask: MaskLike = MASK_ALL) -> int:
        """Remove particles of ``mask`` inside the disk.  Returns how many were removed."""
        return self._call(lib.mpm_particles_erase_circle, _finite("cx", cx), _finite("cy", cy),
                          _finite("r", r), _mask(mask))

    def erase_rect(self, x0: float, y0: float, x1: float, y1: float, mask: MaskLike = MASK_ALL) -> int:
        """Remove particles of ``mask`` inside ``[x0,x1] x [y0,y1]``.  Returns how many were removed."""
        return self._call(lib.mpm_particles_erase_rect, _finite("x0", x0), _finite("y0", y0),
                          _finite("x1", x1), _finite("y1", y1), _mask(mask))

    def convert_circle(self, cx: float, cy: float, r: float, material: int, mask: MaskLike = MASK_ALL) -> int:
        """Change particles of ``mask`` inside the disk to ``material``.  Returns how many changed."""
        return self._call(lib.mpm_particles_convert_circle, _finite("cx", cx), _finite("cy", cy),
                          _finite("r", r), _mask(mask), _material_id(material))

    def convert_rect(self, x0: float, y0: float, x1: float, y1: float, material: int,
                     mask: MaskLike = MASK_ALL) -> int:
        """Change particles of ``mask`` inside the rectangle to ``material``.  Returns how many changed."""
        return self._call(lib.mpm_particles_convert_rect, _finite("x0", x0), _finite("y0", y0),
                          _finite("x1", x1), _finite("y1", y1), _mask(mask), _material_id(material))

    def count(self, mask: MaskLike = MASK_ALL) -> int:
        """Number of particles whose material is in ``mask``."""
        return self._call(lib.mpm_particles_count, _mask(mask))

    def count_in_rect(self, x0: float, y0: float, x1: float, y1: float, mask: MaskLike = MASK_ALL) -> int:
        """Number of particles of ``mask`` inside ``[x0,x1] x [y0,y1]`` (e.g. goal detection)."""
        return self._call(lib.mpm_particles_count_in_rect, _finite("x0", x0), _finite("y0", y0),
                          _finite("x1", x1), _finite("y1", y1), _mask(mask))

    def count_in_circle(self, cx: float, cy: float, r: float, mask: MaskLike = MASK_ALL) -> int:
        """Number of particles of ``mask`` inside the disk."""
        return self._call(lib.mpm_particles_count_in_circle, _finite("cx", cx), _finite("cy", cy),
                          _finite("r", r), _mask(mask))

    # particle readers --------------------------------------------------------------------------
    #
    # There is no zero-copy view: the C API exposes no pointer into the world's
    # particle arrays (and erasing or adding particles moves them), so a view
    # could dangle.  Pass out= to reuse a preallocated array instead.

    def _read(self, fn, out: Optional[np.ndarray], tail: Tuple[int, ...], dtype, ctype: str) -> np.ndarray:
        with self._lock:
            w = self._ptr()
            if out is None:
                s = ffi.new("mpmStats *")
                self._check(lib.mpm_world_get_stats(w, s))
                arr = np.empty((s.particle_count,) + tail, dtype=dtype)
            else:
                arr = out
                if not isinstance(arr, np.ndarray):
                    raise TypeError("out must be a numpy array")
                if arr.dtype != np.dtype(dtype):
                    raise TypeError("out must have dtype %s, got %s" % (np.dtype(dtype), arr.dtype))
                if arr.ndim != 1 + len(tail) or arr.shape[1:] != tail:
                    raise InvalidArgumentError(
                        "out must have shape (M,%s), got %s" % (",".join(map(str, tail)), arr.shape))
                if not arr.flags.c_contiguous or not arr.flags.writeable:
                    raise InvalidArgumentError("out must be C-contiguous and writeable")
            buf = ffi.from_buffer(ctype + "[]", arr, require_writable=True)
            n = self._check(fn(w, buf, arr.shape[0]))
        return arr if out is None else arr[:n]

    def positions(self, out: Optional[np.ndarray] = None, dtype: Any = np.float32) -> np.ndarray:
        """Particle positions, shape (N, 2), metres.

        ``dtype`` is ``np.float32`` (the default, fast and compact) or
        ``np.float64``: the precision the library keeps and tests regions in
        (``mpm_particles_get_positions_f64``).

        Returns a new array (a copy), or fills ``out`` - a C-contiguous array
        of that dtype and of shape (M, 2) with M >= N - and returns ``out[:N]``
        (:class:`CapacityError` if M < N).
        """
        dt = np.dtype(dtype)
        if dt == np.float32:
            return self._read(lib.mpm_particles_get_positions, out, (2,), np.float32, "float")
        if dt == np.float64:
            return self._read(lib.mpm_particles_get_positions_f64, out, (2,), np.float64, "double")
        raise TypeError("positions dtype must be float32 or float64, got %s" % dt)

    def velocities(self, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Particle velocities, shape (N, 2) float32, m/s (``out`` as in :meth:`positions`)."""
        return self._read(lib.mpm_particles_get_velocities, out, (2,), np.float32, "float")

    def ids(self, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Stable particle ids, shape (N,) uint32 (``out`` as in :meth:`positions`).

        Every added particle gets the next id of its world (0, 1, 2, ...) and
        keeps it through steps, erases and converts: ``ids()[k]`` names the
        particle of row ``k`` of the other arrays read at the same time.
        """
        return self._read(lib.mpm_particles_get_ids, out, (), np.uint32, "uint32_t")

    def materials(self, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Particle material ids, shape (N,) uint8 (``out`` as in :meth:`positions`)."""
        return self._read(lib.mpm_particles_get_materials, out, (), np.uint8, "uint8_t")

    def j(self, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Particle volume ratios J, shape (N,) float32 (``out`` as in :meth:`positions`).

        What J is depends on the particle's material model (``mpm_particles_get_j``):

        * FLUID: the tracked volume ratio J (there is no F; :meth:`deformation` is the identity);
        * SNOW: ``det(F) * Jp``, the elastic determinant times the plastic volume ratio
          Jp - the total volume change, not ``det(F)`` alone;
        * ELASTIC, SAND: ``det(F)``.
        """
        return self._read(lib.mpm_particles_get_j, out, (), np.float32, "float")

    def deformation(self, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Deformation gradients F, shape (N, 2, 2) float32 (``F[i, row, col]``; identity for fluids)."""
        return self._read(lib.mpm_particles_get_deformation, out, (2, 2), np.float32, "float")

    # grid ----------------------------------------------------------------------------------------
    def mass_grid(self, mask: MaskLike = MASK_ALL, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Mass of particles of ``mask`` splatted on cells, kg per cell, shape (height, width) float32.

        Row 0 is the bottom row (``grid[y, x]``); flip with ``grid[::-1]`` for an image.
        """
        m = _mask(mask)
        h, w_ = self._size[1], self._size[0]
        if out is None:
            arr = np.empty((h, w_), dtype=np.float32)
        else:
            arr = out
            if not isinstance(arr, np.ndarray) or arr.dtype != np.float32:
                raise TypeError("out must be a float32 numpy array")
            if arr.shape != (h, w_) or not arr.flags.c_contiguous or not arr.flags.writeable:
                raise InvalidArgumentError("out must be a writeable C-contiguous (%d, %d) array" % (h, w_))
        self._call(lib.mpm_grid_mass, m, ffi.from_buffer("float[]", arr, require_writable=True), arr.size)
        return arr

    @property
    def solid_map(self) -> np.ndarray:
        """Solid tags of every cell, shape (height, width) uint8, row 0 at the bottom.

        0 = empty, 1..30 = solid with a caller-chosen tag, :data:`SOLID_BORDER` on
        the border ring.  Assigning an array of that shape (bool: True = tag 1,
        or integer tags 0..30) replaces the whole map; the border ring of the
        array is ignored, so ``w.solid_map = w.solid_map`` round-trips.

        The array read is a **read-only** copy (``m[y, x] = 1`` raises instead
        of silently changing nothing): edit ``m = w.solid_map.copy()`` and assign
        it back, or use :meth:`set_solid_rect` / :meth:`set_solid_circle`.
        """
        arr = np.empty((self._size[1], self._size[0]), dtype=np.uint8)
        self._call(lib.mpm_solid_get_map, ffi.from_buffer("uint8_t[]", arr, require_writable=True), arr.size)
        arr.flags.writeable = False
        return arr

    @solid_map.setter
    def solid_map(self, tags: ArrayLike) -> None:
        self.set_solid_map(tags)

    def set_solid_map(self, tags: ArrayLike) -> None:
        """Replace the solid map from a (height, width) bool or integer array (see :attr:`solid_map`).

        Particles inside cells that become solid are removed.
        """
        arr = np.asarray(tags)
        shape = (self._size[1], self._size[0])
        if arr.dtype.kind not in "biu":
            raise TypeError("solid map must be a bool or integer array, got dtype %s" % arr.dtype)
        if arr.shape != shape:
            raise InvalidArgumentError("solid map must have shape %s (height, width), got %s" % (shape, arr.shape))
        if arr.dtype.kind != "b":
            # border cells are ignored by C (any value); interior tags are 0..30
            inner = arr[1:-1, 1:-1]
            if arr.min() < 0 or arr.max() > 255 or (inner.size and inner.max() >= SOLID_BORDER):
                raise InvalidArgumentError(
                    "solid tags must be in [0, %d] (the border ring is ignored)" % (SOLID_BORDER - 1))
        arr = np.ascontiguousarray(arr, dtype=np.uint8)
        self._call(lib.mpm_solid_set_map, ffi.from_buffer("uint8_t[]", arr), arr.size)

    def set_solid_rect(self, x0: float, y0: float, x1: float, y1: float, tag: int = 1,
                       where: WhereLike = SOLID_ANY) -> int:
        """Set cells whose centre lies in the rectangle to ``tag`` (0 = clear, 1..30 = solid).

        Only cells whose current tag ``t`` has bit ``1 << t`` in ``where`` change;
        border cells never change; particles in cells that become solid are
        removed.  Returns the number of cells changed.
        """
        return self._call(lib.mpm_solid_set_rect, _finite("x0", x0), _finite("y0", y0),
                          _finite("x1", x1), _finite("y1", y1), _integer("tag", tag, 0, 30),
                          int(_as_where(where)))

    def set_solid_circle(self, cx: float, cy: float, r: float, tag: int = 1, where: WhereLike = SOLID_ANY) -> int:
        """Like :meth:`set_solid_rect` over the cells whose centre lies in the disk."""
        return self._call(lib.mpm_solid_set_circle, _finite("cx", cx), _finite("cy", cy),
                          _finite("r", r), _integer("tag", tag, 0, 30), int(_as_where(where)))

    def solid_at(self, x: float, y: float) -> int:
        """Solid tag of the cell containing ``(x, y)`` metres (OutOfDomainError outside the domain)."""
        return self._call(lib.mpm_solid_get, _finite("x", x), _finite("y", y))

    # a look at the world ------------------------------------------------------------------
    def image(
        self,
        scale: int = 1,
        colours: Optional[Mapping[int, Tuple[int, int, int]]] = None,
        background: Tuple[int, int, int] = _view.BACKGROUND,
        solid: Union[Tuple[int, int, int], Mapping[int, Tuple[int, int, int]]] = _view.SOLID,
    ) -> np.ndarray:
        """The world as an RGB uint8 image, shape ``(height*scale, width*scale, 3)``, row 0 at the top.

        Materials in their colours (``mpm.view.COLOURS``, overridden per id by
        ``colours``), solid cells in ``solid``, empty cells in ``background``;
        ``scale`` pixels per cell edge (1..64).  Show it with
        ``matplotlib.pyplot.imshow(world.image())`` or save it with
        ``matplotlib.image.imsave("w.png", world.image(4))``; see :func:`mpm.view.image`.
        """
        return _view.image(self, scale, colours, background, solid)

    @property
    def last_error(self) -> str:
        """The library's message for the last error on this world ("" if none)."""
        with self._lock:
            return ffi.string(lib.mpm_world_last_error(self._ptr())).decode("utf-8", "replace")
