"""The README example runs as written, and examples/dam_break.py writes a real PNG."""
import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT


def _readme_example():
    blocks = []
    for readme in (ROOT / "bindings" / "README.md", ROOT / "README.md"):
        m = re.search(r"<!-- readme-example[^>]*-->\s*```python\n(.*?)```", readme.read_text(), flags=re.S)
        assert m, "example block not found in %s" % readme
        blocks.append(m.group(1))
    assert blocks[0] == blocks[1], "the root README and bindings/README.md show different examples"
    return blocks[0]


def test_readme_example_is_ten_lines_and_runs_as_written(tmp_path):
    code = _readme_example()
    assert len(code.strip().splitlines()) == 10
    script = tmp_path / "readme_example.py"
    script.write_text(code)
    res = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                         cwd=str(tmp_path))
    assert res.returncode == 0, res.stderr
    m = re.fullmatch(r"(\d+) particles, (\d+) water past the rock\n", res.stdout)
    assert m, res.stdout
    total, past = map(int, m.groups())
    assert total > 2000 and 0 < past < total  # the water broke over the rock within one second


def _read_png(path):
    """Decode an 8-bit RGB or RGBA PNG (Pillow checks every chunk's CRC and the zlib stream)."""
    from PIL import Image

    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(path) as im:
        assert im.format == "PNG" and im.mode in ("RGB", "RGBA")
        im.load()
        arr = np.asarray(im)
    if arr.shape[2] == 4:
        assert (arr[:, :, 3] == 255).all()  # opaque
    return arr[:, :, :3]


def test_dam_break_example_writes_a_png(tmp_path):
    pytest.importorskip("matplotlib")  # its PNG writer (the bindings' optional 'view' extra)
    out = tmp_path / "dam.png"
    res = subprocess.run([sys.executable, str(ROOT / "examples" / "dam_break.py"), "--out", str(out),
                          "--seconds", "0.1", "--frames", "2"],
                         capture_output=True, text=True, timeout=600, cwd=str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert "wrote" in res.stdout
    img = _read_png(out)
    assert img.shape == (96 * 3, 2 * 160 * 3 + 6, 3)
    colours = {tuple(c) for c in img.reshape(-1, 3)[::7]}
    for rgb in [(40, 110, 230), (225, 185, 95), (220, 70, 140), (95, 90, 85)]:  # water, sand, jelly, rock
        assert rgb in colours
    left = img[:, : 160 * 3]
    assert (left[-40:-4, 4:100] == (40, 110, 230)).all(axis=2).mean() > 0.3  # water at the bottom left
    assert (left[:20, 3:60] == (40, 110, 230)).all(axis=2).mean() == 0  # and not at the top
