"""Materials: the constitutive :class:`Model` and :class:`Material`, the
parameters of one slot of a world's material table (``mpmMaterialDef``)."""
from __future__ import annotations

import dataclasses
import enum
from typing import Any

from ._checks import _f32_shortest, _finite
from ._mpm_cffi import ffi, lib
from .errors import MaterialError


class Model(enum.IntEnum):
    """Constitutive model of a material (``mpmModel``)."""

    NONE = lib.MPM_MODEL_NONE
    FLUID = lib.MPM_MODEL_FLUID
    ELASTIC = lib.MPM_MODEL_ELASTIC
    SNOW = lib.MPM_MODEL_SNOW
    SAND = lib.MPM_MODEL_SAND


# The float fields of mpmMaterialDef, read from the cffi struct (C order) so the
# Python Material can never drift from the header (a hand-kept list once lost
# wall_friction).  Their one-line docs live in _MATERIAL_DOCS (optional).
_MATERIAL_FIELDS = tuple(name for name, _ in ffi.typeof("mpmMaterialDef").fields if name != "model")
assert all(ffi.typeof("mpmMaterialDef").fields[k + 1][1].type.cname == "float"
           for k in range(len(_MATERIAL_FIELDS))), "mpmMaterialDef fields after model must be float"
_MATERIAL_DOCS = {
    "density": "rest density, kg/m^2",
    "youngs_modulus": "E, Pa (ELASTIC, SNOW, SAND)",
    "poisson_ratio": "nu in [0, 0.5) (ELASTIC, SNOW, SAND)",
    "bulk_modulus": "K, Pa (FLUID)",
    "viscosity": "dynamic viscosity, Pa s (FLUID)",
    "critical_compression": "theta_c (SNOW)",
    "critical_stretch": "theta_s (SNOW)",
    "hardening": "xi (SNOW)",
    "plastic_j_min": "lower clamp of Jp (SNOW)",
    "plastic_j_max": "upper clamp of Jp (SNOW)",
    "friction_angle": "phi, degrees (SAND)",
    "cohesion": "c, Pa (SAND)",
    "friction_delta": "mu(I) rise mu_2 - mu_s of |tau|/p, in [0, 1) (SAND; 0 = rate-independent)",
    "friction_i0": "mu(I) I0, the inertial number of half the rise (SAND)",
    "grain_diameter": "grain diameter d of the inertial number I = gamma_dot d / sqrt(p / rho), m (SAND)",
    "wall_friction": "Coulomb friction against solids (boundary 'separate'), >= 0",
}


def _c_material_fields(cls):
    """Give ``cls`` one float field (default 0.0) per C field, in C order, then make it a dataclass."""
    ann = {"model": Model}
    for f in _MATERIAL_FIELDS:
        ann[f] = float
        setattr(cls, f, 0.0)
    cls.__annotations__ = ann
    cls.__doc__ += "\n    Fields (from ``mpmMaterialDef``, in C order): ``model``, %s.\n" % ", ".join(
        "``%s`` (%s)" % (f, _MATERIAL_DOCS.get(f, "see mpm.h")) for f in _MATERIAL_FIELDS)
    return dataclasses.dataclass(frozen=True)(cls)


@_c_material_fields
class Material:
    """Parameters of one material (``mpmMaterialDef``); fields a model does not use are ignored.

    Use a preset (:meth:`water`, :meth:`sand`, :meth:`jelly`, :meth:`snow`,
    optionally with overrides, e.g. ``Material.water(viscosity=1e-3)``) or
    build one from scratch::

        rubber = Material(Model.ELASTIC, density=1100, youngs_modulus=3e5, poisson_ratio=0.4)

    Values are rounded to float32 (what C stores) and kept as the shortest
    decimal of that float32, so a material read back from a world compares
    equal to the one set.  The library checks the ranges when the
    material is used (``World(materials=...)`` or :meth:`World.set_material`).
    """

    model: Model = Model.NONE
    # the float fields are added by @_c_material_fields from the C struct

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "model", Model(self.model))
        except ValueError:
            raise MaterialError("unknown material model %r" % (self.model,)) from None
        for f in _MATERIAL_FIELDS:
            # store what C will hold (float32), as its shortest decimal: 0.4 stays 0.4
            object.__setattr__(self, f, _f32_shortest(_finite(f, getattr(self, f))))

    # presets ---------------------------------------------------------------
    @classmethod
    def water(cls, **overrides: float) -> "Material":
        """Water preset (``mpm_material_water``), with optional field overrides."""
        return cls._from_c(lib.mpm_material_water()).replace(**overrides)

    @classmethod
    def sand(cls, **overrides: float) -> "Material":
        """Dry sand preset (``mpm_material_sand``), with optional field overrides."""
        return cls._from_c(lib.mpm_material_sand()).replace(**overrides)

    @classmethod
    def jelly(cls, **overrides: float) -> "Material":
        """Jelly preset (``mpm_material_jelly``), with optional field overrides."""
        return cls._from_c(lib.mpm_material_jelly()).replace(**overrides)

    @classmethod
    def snow(cls, **overrides: float) -> "Material":
        """Snow preset (``mpm_material_snow``), with optional field overrides."""
        return cls._from_c(lib.mpm_material_snow()).replace(**overrides)

    @classmethod
    def unused(cls) -> "Material":
        """An empty slot (model NONE)."""
        return cls()

    def replace(self, **changes: Any) -> "Material":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes) if changes else self

    # C conversion ------------------------------------------------------------
    @classmethod
    def _from_c(cls, c) -> "Material":
        return cls(Model(c.model), **{f: float(getattr(c, f)) for f in _MATERIAL_FIELDS})

    def _fill_c(self, c) -> None:
        c.model = int(self.model)
        for f in _MATERIAL_FIELDS:
            setattr(c, f, getattr(self, f))
