"""Argument checks shared by the modules of the ``mpm`` package.

C stays the final authority; these give clear messages early, in Python words.
"""
from __future__ import annotations

import math
import numbers
import operator
from typing import Optional, Sequence, Union

import numpy as np

from .errors import InvalidArgumentError


_U32_MAX = 0xFFFFFFFF
_INT_MIN, _INT_MAX = -(2**31), 2**31 - 1
_FLT_MAX = float(np.finfo(np.float32).max)

Number = Union[int, float]
ArrayLike = Union[np.ndarray, Sequence[Sequence[float]]]


def _finite(name: str, value: Number) -> float:
    # numbers.Real only: float("0.01") would accept strings, and bools are a mistake here
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError("%s must be a real number, got %r" % (name, value))
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise TypeError("%s must be a real number, got %r" % (name, value)) from None
    if not math.isfinite(x) or abs(x) > _FLT_MAX:
        raise InvalidArgumentError("%s must be finite (as float32), got %r" % (name, value))
    return x


def _real(name: str, value: Number) -> float:
    """A real number for a float field; finiteness and range are left to C (inf/NaN pass through)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError("%s must be a real number, got %r" % (name, value))
    return float(value)  # cffi rounds it to the float field (out of range -> inf, which C rejects)


def _integer(name: str, value: int, lo: int, hi: int, error: Optional[type] = None) -> int:
    try:
        i = operator.index(value)
    except TypeError:
        raise TypeError("%s must be an integer, got %r" % (name, value)) from None
    if not lo <= i <= hi:
        raise (error or InvalidArgumentError)("%s must be in [%d, %d], got %d" % (name, lo, hi, i))
    return i


def _points(name: str, data: ArrayLike) -> np.ndarray:
    """Validate an (N, 2) array of real numbers; return it as C-contiguous float32."""
    arr = np.asarray(data)
    if arr.shape == (0,) and not isinstance(data, np.ndarray):  # [] (no rows) = np.zeros((0, 2))
        arr = arr.reshape(0, 2).astype(np.float32)
    if arr.dtype.kind not in "fiu":
        raise TypeError("%s must hold real numbers, got dtype %s" % (name, arr.dtype))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidArgumentError("%s must have shape (N, 2), got %s" % (name, arr.shape))
    with np.errstate(over="ignore", invalid="ignore"):  # overflow to inf is reported below
        out = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.isfinite(out).all():
        bad = int(np.flatnonzero(~np.isfinite(out).all(axis=1))[0])
        raise InvalidArgumentError(
            "%s must be finite (as float32); row %d is %r" % (name, bad, arr[bad].tolist())
        )
    return out


def _f32_shortest(x: float) -> float:
    """The shortest decimal that rounds to the same float32 (e.g. -9.81, not -9.8100004196)."""
    return float(np.format_float_positional(np.float32(x), unique=True, trim="-"))


def _positive(name: str, value: Number) -> float:
    x = _finite(name, value)
    if not x > 0:
        raise InvalidArgumentError("%s must be > 0, got %r" % (name, value))
    return x
