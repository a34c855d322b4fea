"""The raw cffi module must stay in sync with the public header libmpm/include/mpm.h."""
import hashlib
import re

import mpm
from mpm._mpm_cffi import ffi, lib

from conftest import HEADER


def _header():
    text = HEADER.read_text()
    return re.sub(r"/\*.*?\*/", " ", text, flags=re.S)


def test_every_mpm_api_function_is_in_lib():
    names = re.findall(r"\bMPM_API\b[^;{]*?\b(mpm_\w+)\s*\(", _header())
    assert len(names) >= 30, names  # the header parse itself must find the API
    missing = [n for n in names if not callable(getattr(lib, n, None))]
    assert not missing, "functions of mpm.h missing from mpm._mpm_cffi.lib: %s (re-run make python)" % missing


def test_enum_and_define_values_match_header():
    text = _header()
    enums = dict(re.findall(r"\b(MPM_[A-Z_]+)\s*=\s*(-?\d+)", text))
    defines = dict(re.findall(r"#define\s+(MPM_[A-Z_]+)\s+((?:0x[0-9A-Fa-f]+|\d+)u?)\s*$", text, flags=re.M))
    assert "MPM_ERR_UNSTABLE" in enums and "MPM_MAX_MATERIALS" in defines
    for name, value in enums.items():
        assert getattr(lib, name) == int(value), name
    for name, value in defines.items():
        assert getattr(lib, name) == int(value.rstrip("u"), 0), name


def test_struct_fields_match_header():
    text = _header()
    for struct in ("mpmMaterialDef", "mpmWorldDef", "mpmStats"):
        body = re.search(r"typedef struct %s \{(.*?)\} %s;" % (struct, struct), text, flags=re.S).group(1)
        fields = re.findall(r"(\w+)\s*(?:\[[^\]]*\])?\s*;", body)
        assert [f for f, _ in ffi.typeof(struct).fields] == fields


def test_version_matches_header():
    text = HEADER.read_text()
    parts = [re.search(r"#define MPM_VERSION_%s (\d+)" % p, text).group(1) for p in ("MAJOR", "MINOR", "PATCH")]
    assert mpm.version == mpm.__version__ == ".".join(parts)


def test_python_constants_mirror_c():
    assert (mpm.WATER, mpm.SAND, mpm.JELLY, mpm.SNOW) == (0, 1, 2, 3)
    assert mpm.MAX_MATERIALS == lib.MPM_MAX_MATERIALS == 16
    assert mpm.MASK_ALL == 0xFFFFFFFF and mpm.SOLID_ANY == 0xFFFFFFFF
    assert mpm.SOLID_BORDER == 31
    assert [m.value for m in mpm.Model] == [0, 1, 2, 3, 4]
    assert mpm.Boundary.SEPARATE == lib.MPM_BOUNDARY_SEPARATE
    for status in mpm.Status:
        assert status.value == getattr(lib, "MPM_" + status.name)


def _source_digest(libmpm_dir):
    """Same algorithm as source_digest() in bindings/mpm_build.py (a drift fails the test below)."""
    h = hashlib.sha256()
    files = ["include/mpm.h"] + sorted("src/" + p.name for pat in ("*.c", "*.h") for p in (libmpm_dir / "src").glob(pat))
    for rel in files:
        data = (libmpm_dir / rel).read_bytes()
        h.update(rel.encode() + b"\0" + str(len(data)).encode() + b"\0" + data)
    return h.hexdigest()


def test_installed_build_matches_the_repository_sources():
    got = ffi.string(lib.mpm_bindings_source_digest()).decode()
    assert got == _source_digest(HEADER.parents[1]), (
        "the installed mpm extension was built from other libmpm sources: run make python")
