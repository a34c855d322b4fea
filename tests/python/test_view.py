"""World.image() and the demo of ``python -m mpm`` (PNG, GIF, and no window without a display)."""
import os
import re
import struct
import subprocess
import sys

import numpy as np
import pytest

import mpm

WATER_RGB, SAND_RGB = (40, 110, 230), (225, 185, 95)
SOLID_RGB, BACKGROUND_RGB = (95, 90, 85), (18, 20, 28)


def _where(img, rgb):
    return (img == np.array(rgb, np.uint8)).all(axis=2)


@pytest.fixture
def scene():
    with mpm.World(grid=(32, 24), cell_size=1 / 32, capacity=5000) as w:
        w.set_solid_rect(0.4, 0.0, 0.6, 0.2, tag=3)          # a rock at the bottom middle
        w.add_rect(0.05, 0.05, 0.3, 0.3, material=mpm.WATER)  # water at the bottom left
        w.add_circle(0.8, 0.5, 0.1, material=mpm.SAND)        # sand up on the right
        yield w


def test_image_shape_colours_and_orientation(scene):
    img = scene.image()
    assert img.shape == (24, 32, 3) and img.dtype == np.uint8 and img.flags.c_contiguous
    assert scene.image(scale=3).shape == (72, 96, 3)
    water = np.argwhere(_where(img, WATER_RGB))
    sand = np.argwhere(_where(img, SAND_RGB))
    assert len(water) > 40 and len(sand) > 10
    # row 0 is the top: water (y <= 0.3 m, 9.6 cells) sits in the bottom rows, sand around y = 0.5 m
    assert water[:, 0].min() >= 24 - 11 and water[:, 1].max() <= 11
    assert abs(sand[:, 0].mean() - (24 - 0.5 * 32)) < 2 and abs(sand[:, 1].mean() - 0.8 * 32) < 2
    assert tuple(img[0, 0]) == SOLID_RGB and tuple(img[-1, 16]) == SOLID_RGB  # border ring
    assert tuple(img[24 - 1 - 3, 16]) == SOLID_RGB  # the rock (cell x=16, y=3)
    assert tuple(img[3, 16]) == BACKGROUND_RGB  # empty, near the top


def test_image_colours_solid_and_background_can_be_chosen(scene):
    base = scene.image()
    img = scene.image(colours={mpm.WATER: (1, 2, 3)}, solid={3: (200, 0, 0)}, background=(0, 0, 0))
    assert not _where(img, WATER_RGB).any()
    assert (_where(img, (1, 2, 3)) == _where(base, WATER_RGB)).all()
    assert (_where(img, SAND_RGB) == _where(base, SAND_RGB)).all()
    assert tuple(img[24 - 1 - 3, 16]) == (200, 0, 0) and tuple(img[0, 0]) == SOLID_RGB  # rock red, border not
    assert (_where(img, (0, 0, 0)) == _where(base, BACKGROUND_RGB)).all()
    assert tuple(scene.image(solid=(9, 9, 9))[0, 0]) == (9, 9, 9)


def test_image_of_an_empty_world_is_background_inside_a_solid_border():
    with mpm.World(grid=(16, 16), cell_size=1 / 16) as w:
        img = w.image(scale=2)
    assert img.shape == (32, 32, 3)
    assert _where(img[2:-2, 2:-2], BACKGROUND_RGB).all()
    assert _where(img[:2], SOLID_RGB).all() and _where(img[:, -2:], SOLID_RGB).all()


def test_image_rejects_bad_arguments(scene):
    for bad in (0, 65):
        with pytest.raises(mpm.InvalidArgumentError):
            scene.image(scale=bad)
    with pytest.raises(TypeError):
        scene.image(scale="2")
    with pytest.raises(mpm.InvalidArgumentError):
        scene.image(colours={mpm.WATER: (256, 0, 0)})
    with pytest.raises(mpm.InvalidArgumentError):
        scene.image(background=(1, 2))
    with pytest.raises(mpm.MaterialError):
        scene.image(colours={99: (1, 2, 3)})


def _demo(tmp_path, *args, env=None):
    env = dict(os.environ if env is None else env, OMP_WAIT_POLICY="passive")
    return subprocess.run([sys.executable, "-m", "mpm", *args], capture_output=True, text=True, timeout=600,
                          cwd=str(tmp_path), env=env)


def test_python_m_mpm_out_needs_no_matplotlib(tmp_path):
    """--out works after a plain pip install ./bindings: without matplotlib importable."""
    out = tmp_path / "y.png"
    code = ("import sys; sys.modules['matplotlib'] = None; from mpm.demo import main; "
            "sys.exit(main(['--out', %r, '--seconds', '0.05']))" % str(out))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                         env=dict(os.environ, OMP_WAIT_POLICY="passive"))
    assert res.returncode == 0, res.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_python_m_mpm_writes_a_png_of_the_expected_size(tmp_path):
    from PIL import Image  # a dependency of the package: it writes the file
    out = tmp_path / "x.png"
    res = _demo(tmp_path, "--out", str(out), "--seconds", "0.1", "--scale", "2")
    assert res.returncode == 0, res.stderr
    assert "wrote" in res.stdout
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    assert struct.unpack(">II", data[16:24]) == (128 * 2, 80 * 2)  # the demo grid is 128 x 80 cells
    with Image.open(out) as im:
        im.load()  # decodes every chunk (CRCs and zlib checked)
        rgb = np.asarray(im.convert("RGB"))
    assert rgb.shape == (160, 256, 3)
    for colour in (WATER_RGB, SAND_RGB, SOLID_RGB, BACKGROUND_RGB):
        assert _where(rgb, colour).any(), colour


def test_python_m_mpm_writes_an_animated_gif(tmp_path):
    Image = pytest.importorskip("PIL.Image")
    out = tmp_path / "x.gif"
    res = _demo(tmp_path, "--out", str(out), "--seconds", "0.1", "--fps", "20", "--scale", "1")
    assert res.returncode == 0, res.stderr
    with Image.open(out) as im:
        assert im.format == "GIF" and im.size == (128, 80)
        assert im.n_frames == 3  # t = 0, 0.05, 0.1 s


def test_python_m_mpm_without_a_display_asks_for_out(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    res = _demo(tmp_path, env=env)
    assert res.returncode == 2
    assert "no display" in res.stderr and "--out demo.png" in res.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def xvfb_display():
    """A private X display from Xvfb (skips when Xvfb is not installed)."""
    import shutil

    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        pytest.skip("Xvfb is not installed, so no display to open a window on")
    r, w = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(w), "-screen", "0", "800x600x24", "-nolisten", "tcp"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    try:
        with os.fdopen(r) as f:
            number = f.readline().strip()  # written once the server is ready
        assert number.isdigit(), "Xvfb did not start"
        yield ":" + number
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_python_m_mpm_shows_a_window_when_there_is_a_display(tmp_path, xvfb_display):
    pytest.importorskip("matplotlib")
    env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "WAYLAND_DISPLAY")}
    env["DISPLAY"] = xvfb_display
    res = _demo(tmp_path, "--frames", "3", "--scale", "2", env=env)
    if res.returncode == 2 and "no GUI toolkit" in res.stderr:
        pytest.skip("matplotlib has no GUI toolkit here (tkinter, Qt, GTK, wx)")
    assert res.returncode == 0, res.stderr
    m = re.search(r"showed (\d+) frames in a (\S+) window", res.stdout)
    assert m and int(m.group(1)) == 3 and m.group(2).lower() != "agg", res.stdout
    assert list(tmp_path.iterdir()) == []  # a window, no file
