"""Packaging: the distribution is named as the import (``mpm``), the wheel carries
the abi3 tag of its abi3 module and the examples, and a build never reuses a
stale object.  Builds run offline (``--no-build-isolation --no-deps``)."""
import importlib.metadata
import os
import re
import subprocess
import sys
import zipfile

import pytest

import mpm
from conftest import ROOT

BINDINGS = ROOT / "bindings"


def _pip(*args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "pip", *args], capture_output=True, text=True,
                          timeout=900, env=env, cwd=cwd)


def test_pip_show_finds_the_distribution_by_its_import_name():
    res = _pip("show", "mpm")
    assert res.returncode == 0, res.stderr
    assert re.search(r"^Name: mpm$", res.stdout, flags=re.M), res.stdout
    assert re.search(r"^Version: %s$" % re.escape(mpm.version), res.stdout, flags=re.M), res.stdout
    assert importlib.metadata.version("mpm") == mpm.version


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """One wheel built from ./bindings as a user would (pip wheel), offline."""
    out = tmp_path_factory.mktemp("wheel")
    res = _pip("wheel", "-q", "--no-build-isolation", "--no-deps", "-w", str(out), str(BINDINGS))
    assert res.returncode == 0, res.stdout + res.stderr
    (whl,) = out.glob("*.whl")
    return whl


def test_wheel_is_tagged_abi3_when_its_module_is(wheel):
    with zipfile.ZipFile(wheel) as z:
        (so,) = [n for n in z.namelist() if re.fullmatch(r"mpm/_mpm_cffi\..*so", n)]
    abi3_module = so.endswith(".abi3.so")
    if not hasattr(sys, "gettotalrefcount") and sys.implementation.name == "cpython":
        assert abi3_module, so  # cffi builds CPython (release) modules for the limited API
    name, version, py, abi, plat = wheel.name[: -len(".whl")].split("-")
    assert (name, version) == ("mpm", mpm.version)
    if abi3_module:
        assert (py, abi) == ("cp38", "abi3"), wheel.name
    else:
        assert abi != "abi3", wheel.name


def test_wheel_ships_the_examples(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        meta = [n for n in names if n.endswith(".dist-info/METADATA")]
        assert len(meta) == 1 and "\nName: mpm\n" in z.read(meta[0]).decode()
    assert {"mpm/examples/__init__.py", "mpm/examples/dam_break.py", "mpm/__main__.py", "mpm/demo.py",
            "mpm/view.py"} <= names, sorted(names)


def test_installed_wheel_runs_its_example_away_from_the_repository(wheel, tmp_path):
    site = tmp_path / "site"
    res = _pip("install", "-q", "--no-deps", "--no-index", "--target", str(site), str(wheel))
    assert res.returncode == 0, res.stderr
    env = dict(os.environ, PYTHONPATH=str(site), OMP_WAIT_POLICY="passive")
    out = tmp_path / "dam.png"
    res = subprocess.run([sys.executable, "-c", "import mpm; print(mpm.__file__)"], capture_output=True,
                         text=True, env=env, cwd=str(tmp_path), timeout=120)
    assert res.returncode == 0 and res.stdout.startswith(str(site)), res.stdout + res.stderr
    res = subprocess.run([sys.executable, "-m", "mpm.examples.dam_break", "--out", str(out), "--seconds", "0.05",
                          "--frames", "1"], capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=600)
    assert res.returncode == 0, res.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    demo = tmp_path / "demo.png"
    res = subprocess.run([sys.executable, "-m", "mpm", "--out", str(demo), "--seconds", "0.05", "--scale", "1"],
                         capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=600)
    assert res.returncode == 0, res.stderr
    assert demo.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_rebuild_never_reuses_stale_objects(wheel, tmp_path):
    # the wheel fixture has just built ./bindings, so bindings/build/ is up to date:
    # a build with no working compiler must fail, not package the old objects
    env = dict(os.environ, CC="/nonexistent/cc")
    res = _pip("wheel", "-q", "--no-build-isolation", "--no-deps", "-w", str(tmp_path), str(BINDINGS), env=env)
    assert res.returncode != 0, "a build without a compiler succeeded:\n" + res.stdout + res.stderr
    assert "/nonexistent/cc" in res.stdout + res.stderr
    assert not list(tmp_path.glob("*.whl"))
