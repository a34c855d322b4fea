"""``python -m mpm``: the demo scene of :mod:`mpm.demo` in a window, or written to --out."""
import sys

from .demo import main

sys.exit(main())
