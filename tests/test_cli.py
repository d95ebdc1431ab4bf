"""The command line: output files, fields, and bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest

SUMMARY_FIELDS = {
    "scenario": str, "duration_s": float, "wall_time_s": float, "realtime_factor": float,
    "s0": float, "final_e_xi": 3, "final_e_z_norm": float, "max_abs_d1": float,
    "max_abs_tau": 5, "min_singularity_margin": float, "min_sigma_L": float,
    "reachability": dict, "stalled": bool, "warnings": dict,
}
LOG_SHAPES = {"t": (), "q": (8,), "z": (5,), "p": (3,), "xi": (3,), "xi_d": (3,),
              "e_xi": (3,), "z_ref": (5,), "e_z": (5,), "sigma": (5,), "tau": (5,), "d1": (),
              "tau_command": (5,), "progress_scale": ()}
FIGURES = ["path.png", "path_errors.png", "velocity_errors.png", "controls.png"]


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "paper-ideal"
    proc = cli("run", "--scenario", "paper-ideal", "--duration", "0.4", "--out", str(out),
               "--log-rate", "100")
    assert proc.returncode == 0, proc.stderr
    assert "results in" in proc.stdout
    return out


MANIFEST = ".pathfollow-drake.json"


def test_writes_every_file(run_dir):
    names = sorted(p.name for p in run_dir.iterdir())
    files = ["summary.json", "log.npz", "replay.html", *FIGURES]
    assert names == sorted([*files, MANIFEST])
    assert json.loads((run_dir / MANIFEST).read_text())["files"] == \
        ["summary.json", "log.npz", *FIGURES, "replay.html"]
    assert not [p for p in run_dir.parent.iterdir() if p.name.startswith(".")]  # no staging


def test_summary_fields(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    assert set(summary) == set(SUMMARY_FIELDS)
    for name, kind in SUMMARY_FIELDS.items():
        if isinstance(kind, int):
            assert len(summary[name]) == kind and all(np.isfinite(summary[name]))
        else:
            assert isinstance(summary[name], kind)
    assert summary["scenario"] == "paper-ideal"
    assert summary["duration_s"] == pytest.approx(0.4)
    assert summary["realtime_factor"] == pytest.approx(0.4 / summary["wall_time_s"], rel=1e-9)


def test_log_arrays(run_dir):
    log = np.load(run_dir / "log.npz")
    assert set(log.files) == set(LOG_SHAPES)
    n = len(log["t"])
    assert n == 41  # 0.4 s at 100 Hz, both ends
    for name, shape in LOG_SHAPES.items():
        assert log[name].shape == (n, *shape), name
    np.testing.assert_allclose(log["e_xi"], log["xi"] - log["xi_d"], atol=1e-15)
    np.testing.assert_allclose(log["e_z"], log["z"] - log["z_ref"], atol=1e-12)
    summary = json.loads((run_dir / "summary.json").read_text())
    np.testing.assert_allclose(summary["final_e_xi"], log["e_xi"][-1])
    np.testing.assert_allclose(summary["max_abs_tau"], np.abs(log["tau"]).max(axis=0))


@pytest.mark.parametrize("name", FIGURES)
def test_figures_are_non_empty_pngs(run_dir, name):
    data = (run_dir / name).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    image = mpimg.imread(run_dir / name)
    assert image.shape[0] > 300 and image.shape[1] > 300
    assert image[..., :3].std() > 0.05  # not a blank canvas


def test_replay_is_self_contained(run_dir):
    html = (run_dir / "replay.html").read_text()
    assert len(html) > 100_000
    assert "<script" in html and "http://" not in html.split("<script", 1)[0]
    for marker in ("src=\"http", "src='http", "src=\"//"):
        assert marker not in html


def bad_yaml(tmp_path, text, name="bad.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def binary_file(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(Path(sys.executable).read_bytes()[:4096])
    return str(path)


@pytest.mark.parametrize(
    "make_args, message",
    [
        (lambda tmp: ["--scenario", "no-such-scenario"], "unknown scenario"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "name: [broken\n")], "cannot read scenario"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "name: x\nbogus_key: 1\n")], "bogus_key"),
        (lambda tmp: ["--duration", "-1"], "--duration must be positive"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "gains: {Kd: [200, 200]}\n")],
         "gains.Kd must have 5 entries"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "gains: {Kk: [100, -1, 100]}\n")],
         "Kk must be symmetric with positive"),
        (lambda tmp: ["--scenario", str(tmp / "missing.yaml")], "not found"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "path: {type: Chain, start: [1, 0, 0.4], "
                      "heading: [1, 0, 0], pieces: [{type: Arc, radius: 0, angle: 1}]}\n")],
         "chain piece 0 (Arc): radius must be positive"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "controller: {projection_gain: -1}\n")],
         "controller.projection_gain must be >= 0"),
        (lambda tmp: ["--out", str(Path(bad_yaml(tmp, "x", "a_file")) / "sub")], "cannot write"),
        (lambda tmp: ["--realtime"], "--realtime needs --meshcat"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "duration: fast\n", "fast.yaml")],
         "scenario file {tmp}/fast.yaml: field 'duration': could not convert string to float"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "desired: {speed: [1, 2]}\n", "v.yaml")],
         "scenario file {tmp}/v.yaml: field 'desired.speed'"),
        (lambda tmp: ["--scenario", binary_file(tmp)],
         "scenario file {tmp}/binary.yaml is not a text (UTF-8 YAML) file"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "name: /tmp/elsewhere\n")],
         "name '/tmp/elsewhere' must be a name, not a path"),
        (lambda tmp: ["--scenario", bad_yaml(tmp, "name: ../up\n")],
         "name '../up' must be a name, not a path"),
    ],
)
def test_bad_input(tmp_path, make_args, message):
    args = make_args(tmp_path)
    out = tmp_path / "out"
    if "--out" not in args:
        args = [*args, "--out", str(out)]
    before = sorted(p.name for p in tmp_path.iterdir())
    proc = cli("run", *args, "--duration" if "--duration" not in args else "--log-rate",
               "0.05" if "--duration" not in args else "200", cwd=tmp_path)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    lines = [ln for ln in lines if not ln.startswith("INFO:drake:")]
    assert len(lines) == 1, proc.stderr
    assert message.format(tmp=tmp_path) in lines[0]
    assert "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
    assert not out.exists()


def test_default_output_folder(tmp_path):
    proc = cli("run", "--scenario", "paper", "--duration", "0.05", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "results" / "paper" / "summary.json").is_file()
    assert os.listdir(tmp_path / "results") == ["paper"]


def test_progress_line_on_a_terminal(tmp_path):
    """Attached to a terminal, a run draws a bar of simulated time / total."""
    import pty

    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "pathfollow_drake.cli", "run", "--scenario",
                             "paper", "--duration", "0.6", "--out", str(tmp_path / "o")],
                            stdout=slave, stderr=slave, stdin=subprocess.DEVNULL)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    proc.wait(timeout=600)
    os.close(master)
    text = b"".join(chunks).decode()
    assert proc.returncode == 0
    assert "t =   0.60 / 0.60 s 100%|" in text  # a tqdm bar


def test_meshcat_flag_serves_a_live_view(tmp_path):
    proc = cli("run", "--scenario", "paper", "--duration", "0.05", "--meshcat", "--out",
               str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    assert "Meshcat: http://localhost:" in proc.stdout
    assert (tmp_path / "o" / "replay.html").is_file()


def test_realtime_run_is_paced_and_writes_the_outputs(tmp_path):
    """--meshcat --realtime: live controls, real-time pacing (the kinematic loop alone runs
    faster than real time), then the outputs as without it."""
    scenario = bad_yaml(tmp_path, "name: kin\nsimulation: {plant: kinematic}\n", "kin.yaml")
    free = cli("run", "--scenario", scenario, "--duration", "0.8", "--out", str(tmp_path / "f"))
    assert free.returncode == 0, free.stderr
    proc = cli("run", "--scenario", scenario, "--duration", "0.8", "--meshcat", "--realtime",
               "--out", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    assert "Meshcat: http://localhost:" in proc.stdout and "push" in proc.stdout
    names = sorted(p.name for p in (tmp_path / "o").iterdir())
    assert names == sorted(["summary.json", "log.npz", "replay.html", *FIGURES, MANIFEST])
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["duration_s"] == pytest.approx(0.8)
    assert summary["wall_time_s"] >= 0.8 * 0.98
    assert summary["realtime_factor"] <= 1.02
    # untouched sliders: the same logs as the unpaced run without controls
    free_log, log = np.load(tmp_path / "f" / "log.npz"), np.load(tmp_path / "o" / "log.npz")
    np.testing.assert_allclose(log["e_xi"], free_log["e_xi"], rtol=0, atol=1e-9)


def test_a_repaired_robot_file_warns_in_one_line(tmp_path):
    """A vendor-style file with a defect Drake repairs (a finger's inertia fails the
    triangle inequality) runs, and the command line shows the warning as one line naming
    the file and the problem."""
    yaml_file = Path(__file__).parent / "data" / "vendor_mobile_manipulator.yaml"
    proc = cli("run", "--scenario", str(yaml_file), "--duration", "0.02", "--out",
               str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if "warning" in line.lower()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("ModelFileWarning: ")
    assert "vendor_mobile_manipulator.urdf" in lines[0] and "triangle inequality" in lines[0]


def _runs_into(out, scenario, tmp_path, duration="0.05"):
    proc = cli("run", "--scenario", scenario, "--duration", duration, "--out", str(out),
               "--log-rate", "100", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    return proc


def test_two_runs_into_one_folder_leave_exactly_the_second_runs_files(tmp_path):
    """A run with limits (writes limits.png), then one without into the same folder: the
    folder holds the second run's files only, and a file the package did not write."""
    out = tmp_path / "o"
    _runs_into(out, "paper-limited", tmp_path)
    assert (out / "limits.png").is_file()
    (out / "notes.txt").write_text("mine")
    _runs_into(out, "paper-ideal", tmp_path)
    second = ["summary.json", "log.npz", *FIGURES, "replay.html"]
    assert sorted(p.name for p in out.iterdir()) == sorted([*second, MANIFEST, "notes.txt"])
    assert json.loads((out / "summary.json").read_text())["scenario"] == "paper-ideal"
    assert (out / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]  # no staging left


def test_run_into_a_read_only_folder_is_refused_before_simulating(tmp_path):
    """An existing folder that cannot be written (immutable, ``chattr +i``: even root
    cannot create a file in it) is refused in under 10 s, before the simulation starts,
    with one line; the folder is unchanged."""
    import shutil
    import time

    out = tmp_path / "ro"
    out.mkdir()
    (out / "old.txt").write_text("kept")
    (out / MANIFEST).write_text('{"files": []}')  # the package's folder
    if shutil.which("chattr") is None or subprocess.run(
            ["chattr", "+i", str(out)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available on this filesystem")
    try:
        start = time.monotonic()
        proc = cli("run", "--scenario", "paper", "--duration", "30", "--out", str(out))
        elapsed = time.monotonic() - start
    finally:
        subprocess.run(["chattr", "-i", str(out)], check=True)
    assert proc.returncode == 1 and elapsed < 10, (elapsed, proc.stderr)
    assert proc.stderr.strip() == f"pathfollow-drake: error: cannot write to {out}: " \
        "Operation not permitted"
    assert "simulating" not in proc.stdout
    assert sorted(p.name for p in out.iterdir()) == [MANIFEST, "old.txt"]


def test_a_failing_run_creates_no_folders(tmp_path):
    """A run that fails while it runs (Kd = 1e7: the state blows up at once) with --out
    in folders that do not exist yet leaves no folder behind."""
    scenario = bad_yaml(tmp_path, "name: stiff\ngains: {Kd: 10000000.0}\n", "stiff.yaml")
    proc = cli("run", "--scenario", scenario, "--duration", "0.2", "--out",
               str(tmp_path / "new" / "p2" / "X"))
    assert proc.returncode == 1
    assert "the state blew up" in proc.stderr and "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["stiff.yaml"]


def test_a_file_larger_than_1_mb_is_refused_at_once(tmp_path):
    """A 10 MB scenario file is refused from its size, before it is parsed."""
    import time

    path = tmp_path / "huge.yaml"
    path.write_text("name: huge\nbogus: '" + "x" * 10_000_000 + "'\n")
    start = time.monotonic()
    proc = cli("run", "--scenario", str(path), "--out", str(tmp_path / "o"))
    assert proc.returncode == 1 and time.monotonic() - start < 30
    assert proc.stderr.strip() == (f"pathfollow-drake: error: scenario file {path} is 10.0 "
                                   "MB, larger than the 1 MB a scenario file may be")


def test_a_stalled_run_writes_its_outputs_and_exits_with_the_reason(tmp_path):
    """An unreachable line run anyway (reachability: warn): the run stops as stalled, the
    command line writes that run's outputs and exits non-zero with the same one line."""
    scenario = tmp_path / "unreachable.yaml"
    scenario.write_text(
        "name: unreachable\nduration: 3.0\nplant: !KinematicPlantConfig {}\n"
        "path: {type: StraightLine, r0: [1.0, 0.1, 3.0], direction: [1.0, 1.0, 0.05]}\n"
        "limits:\n  reachability: warn\n  joints:\n"
        "    - {joint: wheel_right_joint, velocity: 17.4}\n"
        "    - {joint: wheel_left_joint, velocity: 17.4}\n"
        "    - {joint: q1, velocity: 2.0}\n"
        "    - {joint: q2, lower: 0.0, upper: 0.8, velocity: 0.5}\n"
        "    - {joint: q3, velocity: 2.0}\n")
    out = tmp_path / "out"
    proc = cli("run", "--scenario", str(scenario), "--out", str(out))
    assert proc.returncode == 1
    errors = [line for line in proc.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1 and "progress stalled at s = " in errors[0]
    assert "Traceback" not in proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stalled"] is True and summary["duration_s"] < 3.0
    assert (out / "log.npz").is_file() and (out / "limits.png").is_file()


def test_auto_gains_are_printed_on_one_line_to_paste(tmp_path):
    scenario = tmp_path / "auto.yaml"
    scenario.write_text("name: auto\nduration: 0.05\ngains: {auto: true}\nnominal: {}\n")
    proc = cli("run", "--scenario", str(scenario), "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if line.startswith("computed gains:")]
    assert len(lines) == 1
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert lines[0] == f"computed {summary['gains']}"
    from pydrake.common.yaml import yaml_load

    pasted = yaml_load(data=summary["gains"])["gains"]  # the line reads back as YAML
    assert set(pasted) == {"Kk", "Kd", "K", "Lambda"} and len(pasted["Kd"]) == 5
