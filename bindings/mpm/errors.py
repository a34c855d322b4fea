"""Exceptions of the ``mpm`` package, one per negative ``mpmStatus`` of the C API.

Each carries the library's message (``mpm_world_last_error``) in ``.message``
with ``.status`` and ``.status_name``; :class:`MpmError` is the base of all.
"""
from __future__ import annotations

import enum
from typing import Optional

from ._mpm_cffi import ffi, lib


class Status(enum.IntEnum):
    """Status codes of the C API (``mpmStatus``); negative values are errors."""

    OK = lib.MPM_OK
    ERR_NULL = lib.MPM_ERR_NULL
    ERR_INVALID = lib.MPM_ERR_INVALID
    ERR_OUT_OF_DOMAIN = lib.MPM_ERR_OUT_OF_DOMAIN
    ERR_CAPACITY = lib.MPM_ERR_CAPACITY
    ERR_MATERIAL = lib.MPM_ERR_MATERIAL
    ERR_NOMEM = lib.MPM_ERR_NOMEM
    ERR_UNSTABLE = lib.MPM_ERR_UNSTABLE
    ERR_STOPPED = lib.MPM_ERR_STOPPED


class MpmError(Exception):
    """Base class of every error raised by libmpm or by this layer's input checks.

    Attributes:
        status: the (negative) ``mpmStatus`` code.
        message: the library's message (``mpm_world_last_error``) or, for an
            error caught in Python before reaching C, a description of it.
    """

    status: int = 0

    def __init__(self, message: str, status: Optional[int] = None) -> None:
        if status is not None:
            self.status = int(status)
        self.message = message
        super().__init__(message)

    @property
    def status_name(self) -> str:
        """Short English name of the status (``mpm_status_string``)."""
        return ffi.string(lib.mpm_status_string(self.status)).decode("utf-8", "replace")

    def __str__(self) -> str:
        # the message alone (the exception class already names the kind of error);
        # the C status name stays available as .status_name
        return self.message or self.status_name


class NullArgumentError(MpmError, ValueError):
    """``MPM_ERR_NULL``: a required argument was missing (also: the world is closed)."""

    status = lib.MPM_ERR_NULL


class InvalidArgumentError(MpmError, ValueError):
    """``MPM_ERR_INVALID``: a value was NaN, infinite, out of range, or of the wrong shape."""

    status = lib.MPM_ERR_INVALID


class OutOfDomainError(MpmError, ValueError):
    """``MPM_ERR_OUT_OF_DOMAIN``: a point lies outside the domain interior or in a solid cell."""

    status = lib.MPM_ERR_OUT_OF_DOMAIN


class CapacityError(MpmError, ValueError):
    """``MPM_ERR_CAPACITY``: the world's particle capacity (or an output array) is too small.

    A ``ValueError`` rather than a ``MemoryError``: the capacity is a fixed
    limit the caller chose, nothing ran out of memory, and the world is unchanged.
    """

    status = lib.MPM_ERR_CAPACITY


class MaterialError(MpmError, ValueError):
    """``MPM_ERR_MATERIAL``: unknown or unset material id (or a model change of a slot in use)."""

    status = lib.MPM_ERR_MATERIAL


class OutOfMemoryError(MpmError, MemoryError):
    """``MPM_ERR_NOMEM``: a memory allocation in the library failed."""

    status = lib.MPM_ERR_NOMEM


class SimulationUnstable(MpmError, RuntimeError):
    """``MPM_ERR_UNSTABLE``: a step could not keep the state finite (the message names the check)."""

    status = lib.MPM_ERR_UNSTABLE


class StepStopped(MpmError):
    """``MPM_ERR_STOPPED``: a step's progress callback stopped it; the substeps taken are kept."""

    status = lib.MPM_ERR_STOPPED


_ERRORS = {
    cls.status: cls
    for cls in (
        NullArgumentError,
        InvalidArgumentError,
        OutOfDomainError,
        CapacityError,
        MaterialError,
        OutOfMemoryError,
        SimulationUnstable,
        StepStopped,
    )
}


def _error_for(status: int, message: str) -> MpmError:
    """The exception for a negative C status (an unknown code gives a plain MpmError)."""
    cls = _ERRORS.get(int(status), MpmError)
    return cls(message, status)


def _status_name(status: int) -> str:
    return ffi.string(lib.mpm_status_string(status)).decode("utf-8", "replace")
