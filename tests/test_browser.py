"""replay.html opens in headless Chromium without network and shows the robot and the
path; a live tuned run shows its controls in the Meshcat page."""

import os
import re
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


def need_chromium():
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is missing: .ci/run installs the Debian package")
        pytest.skip("chromium is not installed (apt-get install chromium)")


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
    need_chromium()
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


def pixel_box(mask):
    """(left, right, top, bottom) of the True pixels."""
    rows, cols = np.nonzero(mask)
    return cols.min(), cols.max(), rows.min(), rows.max()


def test_replay_first_view_holds_the_robot_and_the_path(replay, tmp_path):
    """The camera is framed on the path's and the robot's bounding box: both are inside
    the image, at least 3 % of its size away from every border."""
    need_chromium()
    image = screenshot(replay.as_uri(), tmp_path / "replay.png")
    height, width, _ = image.shape
    # the arm (orange and blue links, unique in the scene) and the path (green line)
    robot = (np.all(np.abs(image - [0.95, 0.55, 0.15]) < 0.15, axis=-1)
             | np.all(np.abs(image - [0.2, 0.45, 0.85]) < 0.15, axis=-1))
    path = np.all(np.abs(image - [0.1, 0.6, 0.2]) < 0.12, axis=-1)
    assert robot.sum() > 500, robot.sum()
    assert path.sum() > 30, path.sum()
    for name, mask in (("robot", robot), ("path", path)):
        left, right, top, bottom = pixel_box(mask)
        assert left > 0.03 * width and right < 0.97 * width, (name, left, right)
        assert top > 0.03 * height and bottom < 0.97 * height, (name, top, bottom)
    # and the robot is not a speck: the view is fitted, not merely far away
    left, right, top, bottom = pixel_box(robot)
    assert (bottom - top) > 0.15 * height, (top, bottom)


def dump_dom(url, budget_ms=10000):
    profile = tempfile.mkdtemp()
    try:
        proc = subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--enable-unsafe-swiftshader", f"--user-data-dir={profile}",
             f"--virtual-time-budget={budget_ms}", "--dump-dom", url],
            capture_output=True, text=True, timeout=180, check=False)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    return proc.stdout


def test_live_run_shows_the_tuning_controls(tmp_path):
    """run --meshcat --realtime prints the viewer's address; the page it serves holds a
    slider per gain and for the desired speed and offsets, at the scenario's values, and
    the push and stop buttons."""
    need_chromium()
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "pathfollow_drake.cli", "run", "--scenario", "paper",
         "--duration", "4", "--meshcat", "--realtime", "--out", str(tmp_path / "o")],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True)
    try:
        url = None
        for line in proc.stdout:
            match = re.match(r"Meshcat: (http://\S+)", line)
            if match:
                url = match.group(1)
                break
        assert url is not None
        dom = dump_dom(url, budget_ms=5000)
    finally:
        out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    assert (tmp_path / "o" / "replay.html").is_file()
    names = re.findall(r'<span class="property-name"[^>]*>([^<]+)</span>', dom)
    assert names[-10:] == ["Kk", "Kd", "K", "Lambda", "boundary_layer", "v_d", "d2_d",
                           "d3_d", "push", "stop"], names
    # slider fill = (value - min) / (max - min): Kk 100 in [1, 300], Kd 200 in [1, 1000],
    # v_d 0.1 in [0, 0.5], d2_d and d3_d 0 in [-0.2, 0.2]
    fills = [float(w) for w in re.findall(r'class="slider-fg" style="width: ([0-9.]+)%', dom)]
    np.testing.assert_allclose(fills[-8:], [100 * 99 / 299, 100 * 199 / 999, 10.0,
                                            100 * 0.09 / 9.99, 0.0, 20.0, 50.0, 50.0],
                               rtol=1e-4)
