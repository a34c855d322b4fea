"""setuptools entry point: metadata lives in pyproject.toml; this file adds the
cffi extension (see mpm_build.py), takes the version from mpm.h, and bundles
the libmpm C sources into sdists so they build away from the repository."""
import os
import re
import shutil

from setuptools import setup
from setuptools.command.sdist import sdist as _sdist

HERE = os.path.dirname(os.path.abspath(__file__))


def _libmpm_dir():
    for d in (os.environ.get("MPM_LIBMPM_DIR"), os.path.join(HERE, "..", "libmpm"), os.path.join(HERE, "libmpm")):
        if d and os.path.isfile(os.path.join(d, "include", "mpm.h")):
            return os.path.normpath(d)
    raise SystemExit(
        "error: libmpm sources not found (expected ../libmpm/include/mpm.h next to bindings/, "
        "a bundled ./libmpm, or $MPM_LIBMPM_DIR). Install from the libmpm repository: pip install ./bindings"
    )


def _version():
    with open(os.path.join(_libmpm_dir(), "include", "mpm.h")) as f:
        text = f.read()
    parts = [re.search(r"#define\s+MPM_VERSION_%s\s+(\d+)" % p, text).group(1) for p in ("MAJOR", "MINOR", "PATCH")]
    return ".".join(parts)


class sdist(_sdist):
    """Bundle libmpm's header and sources as ./libmpm inside the sdist."""

    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        src = _libmpm_dir()
        dst = os.path.join(base_dir, "libmpm")
        for sub, pats in (("include", (".h",)), ("src", (".c", ".h"))):
            os.makedirs(os.path.join(dst, sub), exist_ok=True)
            for name in sorted(os.listdir(os.path.join(src, sub))):
                if name.endswith(pats):
                    shutil.copy2(os.path.join(src, sub, name), os.path.join(dst, sub, name))


setup(
    version=_version(),
    packages=["mpm"],
    package_data={"mpm": ["py.typed"]},
    zip_safe=False,
    cffi_modules=["mpm_build.py:ffibuilder"],
    cmdclass={"sdist": sdist},
)
