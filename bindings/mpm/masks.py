"""Material ids and the two kinds of bit masks: :class:`Mask` (a set of
materials, for ``count``, ``erase_*``, ``convert_*``, ``mass_grid``) and
:class:`SolidMask` (a set of solid tags, for the ``where`` argument of the
solid edits).  A bare int is never taken as a mask, so a material id or a
tag cannot be misread as bits.
"""
from __future__ import annotations

from typing import Sequence, Tuple, Union

import numpy as np

from ._checks import _integer
from ._mpm_cffi import lib
from .errors import InvalidArgumentError, MaterialError

#: Number of material slots in a world (ids 0 .. MAX_MATERIALS-1).
MAX_MATERIALS: int = int(lib.MPM_MAX_MATERIALS)


class MaterialId(int):
    """A material id, 0 .. MAX_MATERIALS-1.  Where a mask is expected it selects
    that one material; ``WATER | SAND`` is a :class:`Mask`."""

    _names: dict = {}

    def __repr__(self) -> str:
        name = MaterialId._names.get(int(self))
        return "mpm." + name if name else "mpm.MaterialId(%d)" % int(self)

    def __or__(self, other: object) -> "Mask":
        return Mask(int(Mask(1 << int(self))) | int(_as_mask(other)))

    __ror__ = __or__


class _Bits(int):
    """A 32-bit mask; built only from an integer (not a bool) in 0 .. 2^32 - 1."""

    def __new__(cls, bits: int = 0):
        if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)):
            raise TypeError("%s(bits) takes an integer bit mask, got %r" % (cls.__name__, bits))
        if not 0 <= int(bits) <= 0xFFFFFFFF:
            raise InvalidArgumentError("a %s has 32 bits: got %d" % (cls.__name__, int(bits)))
        return super().__new__(cls, int(bits))


class Mask(_Bits):
    """A set of materials as a bit mask (bit m selects material id m): build it
    with :func:`mask`, ``WATER | SAND``, or ``Mask(bits)`` from raw bits.  A bare
    int is not taken as a mask, so that a material id cannot be misread as one."""

    def __or__(self, other: object) -> "Mask":
        return Mask(int(self) | int(_as_mask(other)))

    __ror__ = __or__

    def __and__(self, other: object) -> "Mask":
        return Mask(int(self) & int(_as_mask(other)))

    __rand__ = __and__

    def __contains__(self, material: object) -> bool:
        return bool((int(self) >> _material_id(material)) & 1)

    @property
    def materials(self) -> Tuple[int, ...]:
        """The material ids the mask selects."""
        return tuple(m for m in range(32) if (int(self) >> m) & 1)

    def __repr__(self) -> str:
        if int(self) == 0xFFFFFFFF:
            return "mpm.ALL"
        return "mpm.mask(%s)" % ", ".join(repr(MaterialId(m)) if m < MAX_MATERIALS else str(m) for m in self.materials)


class SolidMask(_Bits):
    """A set of solid tags as a bit mask, for the ``where`` argument of the solid
    edits (bit t selects cells whose tag is t): :func:`solid_mask`, or
    :data:`SOLID_ANY`."""

    def __or__(self, other: object) -> "SolidMask":
        return SolidMask(int(self) | int(_as_where(other)))

    __ror__ = __or__

    @property
    def tags(self) -> Tuple[int, ...]:
        """The solid tags the mask selects."""
        return tuple(t for t in range(32) if (int(self) >> t) & 1)

    def __repr__(self) -> str:
        return "mpm.SOLID_ANY" if int(self) == 0xFFFFFFFF else "mpm.solid_mask(%s)" % ", ".join(map(str, self.tags))


#: What a ``mask`` argument takes: a Mask, a material id, or a sequence of ids.
MaskLike = Union[Mask, MaterialId, Sequence[int]]
#: What a ``where`` argument takes: a SolidMask or a sequence of tags.
WhereLike = Union[SolidMask, Sequence[int]]

#: Material mask selecting every material (also :data:`ALL`).
MASK_ALL: Mask = Mask(int(lib.MPM_MASK_ALL))
ALL: Mask = MASK_ALL
#: Solid tag of the domain border ring.
SOLID_BORDER: int = int(lib.MPM_SOLID_BORDER)
#: Solid tag mask selecting every tag (for the ``where`` argument of solid edits).
SOLID_ANY: SolidMask = SolidMask(int(lib.MPM_SOLID_ANY))

#: Material ids of the default material table.
WATER: MaterialId = MaterialId(int(lib.MPM_WATER))
SAND: MaterialId = MaterialId(int(lib.MPM_SAND))
JELLY: MaterialId = MaterialId(int(lib.MPM_JELLY))
SNOW: MaterialId = MaterialId(int(lib.MPM_SNOW))
MaterialId._names.update({int(WATER): "WATER", int(SAND): "SAND", int(JELLY): "JELLY", int(SNOW): "SNOW"})


def _material_id(value: int) -> int:
    if isinstance(value, (Mask, SolidMask)):
        raise TypeError("material must be one material id, got the mask %r" % (value,))
    return _integer("material", value, 0, MAX_MATERIALS - 1, MaterialError)


def _as_mask(value: object, name: str = "mask") -> Mask:
    """A material mask from a Mask, a material id, or a sequence of ids; never
    from a bare int (which would read a material id as bits)."""
    if isinstance(value, Mask):
        return value
    if isinstance(value, MaterialId):
        return Mask(1 << int(value))
    if isinstance(value, (list, tuple)):
        return mask(*value)
    raise TypeError("%s must be a material mask: mpm.mask(mpm.WATER, ...), a material id such as mpm.SAND, "
                    "a sequence of ids, or mpm.ALL; got %r (a bare int is not taken as a mask)" % (name, value))


def _mask(value: object, name: str = "mask") -> int:
    return int(_as_mask(value, name))


def _as_where(value: object) -> SolidMask:
    if isinstance(value, SolidMask):
        return value
    if isinstance(value, (list, tuple)):
        return solid_mask(*value)
    raise TypeError("where must be a solid tag mask: mpm.solid_mask(tag, ...), a sequence of tags, or "
                    "mpm.SOLID_ANY; got %r (a bare int is not taken as a mask)" % (value,))


def mask(*materials: int) -> Mask:
    """Material mask selecting the given material ids, e.g. ``mask(WATER, SAND)``.

    ``mask()`` selects nothing; use :data:`ALL` for every material.
    """
    m = 0
    for mid in materials:
        m |= 1 << _material_id(mid)
    return Mask(m)


def solid_mask(*tags: int) -> SolidMask:
    """Solid tag mask selecting the given tags (0 = empty, 1..30, 31 = border),
    for the ``where`` argument of the solid edits; ``solid_mask()`` selects nothing."""
    m = 0
    for t in tags:
        m |= 1 << _integer("tag", t, 0, 31)
    return SolidMask(m)
