"""Example scenes shipped with the package; run one with ``python -m mpm.examples.<name>``:

* ``dam_break``: a water column, a sand pile, a rock step and a jelly block,
  written as a PNG contact sheet (``python -m mpm.examples.dam_break --out dam_break.png``).
"""
