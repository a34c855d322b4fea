"""setuptools entry point: metadata lives in pyproject.toml; this file adds the
cffi extension (see mpm_build.py), takes the version from mpm.h, bundles the
libmpm C sources into sdists so they build away from the repository, tags
wheels abi3 when the extension is built for the limited API, and starts every
build from an empty build/lib* and build/temp* so no stale object or file is
reused."""
import os
import re
import shutil

from setuptools import setup
from setuptools.command.sdist import sdist as _sdist

try:
    from setuptools.command.build import build as _build  # setuptools >= 64
except ImportError:
    from distutils.command.build import build as _build

try:
    from setuptools.command.bdist_wheel import bdist_wheel as _bdist_wheel  # setuptools >= 70.1
except ImportError:
    from wheel.bdist_wheel import bdist_wheel as _bdist_wheel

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


class build(_build):
    """Remove the previous build's build/lib* and build/temp* first.

    setuptools skips compiling when an object is newer than its source, and it
    never deletes files from build/lib, so a rebuild could package objects made
    by another compiler, other flags or a removed module.  Every build compiles
    from scratch instead (a build without a working compiler fails)."""

    def run(self):
        for d in (self.build_lib, self.build_temp, self.build_platlib, self.build_purelib):
            if d and os.path.isdir(d):
                shutil.rmtree(d)
        super().run()


class bdist_wheel(_bdist_wheel):
    """Tag the wheel ``cp38-abi3`` when every extension is built for the limited API
    (cffi does so on release CPython builds, and names the module ``*.abi3.so``)."""

    def finalize_options(self):
        exts = self.distribution.ext_modules or []
        if exts and all(getattr(e, "py_limited_api", False) for e in exts):
            self.py_limited_api = "cp38"  # requires-python >= 3.8
        super().finalize_options()


setup(
    version=_version(),
    packages=["mpm", "mpm.examples"],
    package_data={"mpm": ["py.typed"]},
    zip_safe=False,
    cffi_modules=["mpm_build.py:ffibuilder"],
    cmdclass={"sdist": sdist, "build": build, "bdist_wheel": bdist_wheel},
)
