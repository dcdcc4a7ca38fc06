"""The real viewer as a user sees it: a screenshot of a saved run on a virtual screen is not blank.

Needs ``xvfb-run`` and a Vulkan driver (CI installs them); skips elsewhere naming the packages.
"""

from __future__ import annotations

import importlib.util
import os
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from fuzzy_mujoco.cli.main import main

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "screenshot.py"


def _load_script():
    spec = importlib.util.spec_from_file_location("screenshot_script", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def read_png(path: Path) -> np.ndarray:
    """Decode an 8-bit RGB/RGBA non-interlaced PNG (what the viewer writes) to (h, w, channels).

    Pillow when installed (matplotlib brings it); otherwise a small decoder (a few seconds).
    """
    try:
        from PIL import Image

        with Image.open(path) as im:
            return np.asarray(im)
    except ImportError:
        pass
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    w, h, depth, ctype, _, _, interlace = hdr
    assert depth == 8 and ctype in (2, 6) and interlace == 0, hdr
    ch = 3 if ctype == 2 else 4
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + w * ch)
    out = np.zeros((h, w * ch), np.int32)
    prev = np.zeros(w * ch, np.int32)
    for y in range(h):
        f, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:  # sub, average, paeth need the left neighbour: decode byte by byte
            cur = np.zeros_like(line)
            for x in range(line.size):
                a = cur[x - ch] if x >= ch else 0
                b, c = prev[x], prev[x - ch] if x >= ch else 0
                if f == 1:
                    pred = a
                elif f == 3:
                    pred = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (line[x] + pred) & 255
        out[y] = prev = cur
    return out.reshape(h, w, ch).astype(np.uint8)


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory):
    shot = _load_script()
    why = shot.missing_requirements()
    if why:
        msg = f"no virtual screen for the viewer: {why} (apt-get install xvfb mesa-vulkan-drivers libvulkan1)"
        if os.environ.get("CI"):  # .ci/run installs them: in CI a missing viewer is a failure, not a skip
            pytest.fail(msg)
        pytest.skip(msg)
    run = tmp_path_factory.mktemp("shot") / "run"
    assert main(["run", "--quiet", "--set", "sim.duration=2", "--rerun", "save", "--out", str(run)]) == 0
    return shot, run


@pytest.mark.parametrize("recipe", [False, True], ids=["settled", "recipe"])
def test_the_screenshot_of_a_saved_run_is_not_blank(saved_run, tmp_path, recipe):
    shot, run = saved_run
    png = shot.take_screenshot(run, tmp_path / "shot.png", timeout=40, recipe=recipe)
    w, h = struct.unpack(">II", png.read_bytes()[16:24])
    win_w, win_h = (int(v) for v in shot.WINDOW_SIZE.split("x"))
    # the viewer renders at its own pixels-per-point (2 under Xvfb here), so a whole multiple of the window
    assert w * win_h == h * win_w and w >= win_w and w % win_w == 0, (w, h)
    pix = read_png(png)[..., :3].astype(float)
    assert pix.std() > 10, "the screenshot is (nearly) one flat colour"
    step = max(1, w // 700)  # a subsample is enough to count colours
    colours = np.unique(pix[::step, ::step].reshape(-1, 3), axis=0)
    assert len(colours) > 200, f"only {len(colours)} distinct colours"


def test_missing_packages_are_named(monkeypatch, tmp_path):
    shot = _load_script()
    monkeypatch.setattr(shot.shutil, "which", lambda name: None)
    monkeypatch.setattr(shot.glob, "glob", lambda pattern: [])
    why = shot.missing_requirements()
    assert "xvfb-run" in why and "libvulkan1" in why and "mesa-vulkan-drivers" in why
    assert shot.APT_HINT in why
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.rrd").write_bytes(b"")
    with pytest.raises(shot.ScreenshotError, match="apt-get install -y xvfb mesa-vulkan-drivers libvulkan1") as exc:
        shot.take_screenshot(run, tmp_path / "x.png")
    assert exc.value.missing
    assert shot.main([str(tmp_path / "nope")]) == 2
