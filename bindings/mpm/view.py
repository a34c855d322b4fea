"""A look at a world: :func:`image` rasterises it into an RGB array (numpy only;
``World.image`` calls it).  Showing or saving that array is left to matplotlib
or Pillow (``pip install './bindings[view]'``; see ``python -m mpm``)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Mapping, Optional, Tuple, Union

import numpy as np

from ._checks import _integer
from .errors import InvalidArgumentError
from .masks import JELLY, MAX_MATERIALS, SAND, SNOW, WATER, _material_id

if TYPE_CHECKING:  # pragma: no cover
    from .world import World

RGB = Tuple[int, int, int]

#: Colour of empty cells.
BACKGROUND: RGB = (18, 20, 28)
#: Colour of solid cells (every tag, the border ring included).
SOLID: RGB = (95, 90, 85)
#: Default colour of each material id: the four presets, then distinct colours for the other slots.
COLOURS: Tuple[RGB, ...] = (
    (40, 110, 230),   # WATER
    (225, 185, 95),   # SAND
    (220, 70, 140),   # JELLY
    (240, 240, 250),  # SNOW
    (120, 200, 90), (250, 130, 40), (150, 100, 220), (60, 200, 200),
    (200, 60, 50), (170, 170, 60), (110, 70, 40), (250, 200, 220),
    (90, 140, 110), (200, 120, 200), (140, 160, 255), (255, 255, 120),
)
assert len(COLOURS) == MAX_MATERIALS
assert COLOURS[WATER] == (40, 110, 230) and COLOURS[SAND] == (225, 185, 95)
assert COLOURS[JELLY] == (220, 70, 140) and COLOURS[SNOW] == (240, 240, 250)


def _rgb(name: str, value: object) -> np.ndarray:
    arr = np.asarray(value)
    if arr.shape != (3,) or arr.dtype.kind not in "iu":
        raise InvalidArgumentError("%s must be an (r, g, b) triple of integers 0..255, got %r" % (name, value))
    if arr.min() < 0 or arr.max() > 255:
        raise InvalidArgumentError("%s must be an (r, g, b) triple of integers 0..255, got %r" % (name, value))
    return arr.astype(np.uint8)


def image(
    world: "World",
    scale: int = 1,
    colours: Optional[Mapping[int, RGB]] = None,
    background: RGB = BACKGROUND,
    solid: Union[RGB, Mapping[int, RGB]] = SOLID,
) -> np.ndarray:
    """The world as an RGB image: shape ``(height*scale, width*scale, 3)``, dtype uint8.

    Row 0 is the **top** of the domain (image order, ready for
    ``matplotlib.pyplot.imshow`` or ``matplotlib.image.imsave``; the world's
    own arrays have row 0 at the bottom).  Each cell is ``scale`` x ``scale``
    pixels (``scale`` 1..64).  Solid cells are drawn in ``solid`` (one RGB, or
    a mapping ``{tag: rgb}``, unlisted tags in :data:`SOLID`), empty cells in
    ``background``, and each particle as a dot of ``ceil(scale / 2)`` pixels
    in the colour of its material (:data:`COLOURS`, overridden per id by
    ``colours``).  Where dots overlap, the later particle is drawn on top.
    """
    scale = _integer("scale", scale, 1, 64)
    palette = np.array(COLOURS, np.uint8)
    for mid, rgb in (colours or {}).items():
        palette[_material_id(mid)] = _rgb("colours[%d]" % int(mid), rgb)
    w, h = world.grid
    tags = world.solid_map  # (h, w), row 0 at the bottom
    cells = np.empty((h, w, 3), np.uint8)
    cells[:] = _rgb("background", background)
    if isinstance(solid, Mapping):
        cells[tags != 0] = SOLID
        for tag, rgb in solid.items():
            cells[tags == _integer("solid tag", tag, 1, 31)] = _rgb("solid[%d]" % tag, rgb)
    else:
        cells[tags != 0] = _rgb("solid", solid)
    img = np.repeat(np.repeat(cells, scale, axis=0), scale, axis=1)
    xy = world.positions()
    mats = world.materials()
    n = min(len(xy), len(mats))
    if n:
        with np.errstate(invalid="ignore"):
            px = np.clip(np.floor(xy[:n, 0] / world.cell_size * scale), 0, w * scale - 1).astype(np.intp)
            py = np.clip(np.floor(xy[:n, 1] / world.cell_size * scale), 0, h * scale - 1).astype(np.intp)
        rgb = palette[mats[:n]]
        dot = (scale + 1) // 2
        for oy in range(dot):
            for ox in range(dot):
                img[np.minimum(py + oy, h * scale - 1), np.minimum(px + ox, w * scale - 1)] = rgb
    return np.ascontiguousarray(img[::-1])
