"""replay.html opens in headless Chromium without network and shows the robot."""

import os
import shutil
import subprocess
import sys
import tempfile

import matplotlib.image as mpimg
import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay")
    proc = subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", "run", "--scenario",
                           "paper", "--duration", "0.3", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return out / "replay.html"


def screenshot(url, target):
    profile = tempfile.mkdtemp()
    try:
        subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--enable-unsafe-swiftshader", f"--user-data-dir={profile}",
             "--window-size=1024,768", "--timeout=15000", f"--screenshot={target}", url],
            capture_output=True, timeout=180, check=False)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    return mpimg.imread(target)[..., :3]


def test_replay_renders_the_robot(replay, tmp_path):
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs the Debian package")
        pytest.skip("chromium is not installed (apt-get install chromium)")
    blank = tmp_path / "blank.html"
    blank.write_text("<html><body></body></html>")
    empty = screenshot(blank.as_uri(), tmp_path / "blank.png")
    image = screenshot(replay.as_uri(), tmp_path / "replay.png")
    assert image.shape == (768, 1024, 3)
    assert not np.allclose(image, empty)
    # the arm links are orange (0.95, 0.55, 0.15) and the wheels near-black: both show
    orange = np.all(np.abs(image - [0.95, 0.55, 0.15]) < [0.15, 0.15, 0.15], axis=-1)
    assert orange.sum() > 50, orange.sum()
    colors = np.unique((image * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colors) > 200  # shaded 3D scene, not a flat page
