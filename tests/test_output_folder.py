"""A run's output folder is replaced whole by renames or left untouched; a folder the
package did not write is refused unless the user says to overwrite it; staging folders
of killed runs are removed by the next run beside them."""

import json
import os
import signal
import subprocess
import sys

import pytest

from pathfollow_drake.run import output_folder
from pathfollow_drake.run.output_folder import MANIFEST, STAGING_PREFIX, OutputFolder


def _stage(folder, files):
    for name, text in files.items():
        (folder.staging / name).write_text(text)
    return list(files)


def _package_folder(out, files):
    out.mkdir(parents=True)
    for name, text in files.items():
        (out / name).write_text(text)
    (out / MANIFEST).write_text(json.dumps({"files": list(files)}))


def _contents(folder):
    return {p.name: p.read_text() for p in folder.iterdir() if p.is_file()}


def test_a_commit_is_the_new_run_with_the_users_own_files_kept(tmp_path):
    out = tmp_path / "o"
    _package_folder(out, {"summary.json": "old", "limits.png": "old"})
    (out / "notes.txt").write_text("mine")
    (out / "mine").mkdir()
    (out / "mine" / "a.txt").write_text("a")
    folder = OutputFolder(out)
    folder.commit(_stage(folder, {"summary.json": "new", "log.npz": "new"}))
    folder.discard()
    assert _contents(out) == {"summary.json": "new", "log.npz": "new", "notes.txt": "mine",
                              MANIFEST: json.dumps({"files": ["summary.json", "log.npz"]},
                                                   indent=2) + "\n"}
    assert (out / "mine" / "a.txt").read_text() == "a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]  # nothing aside or staged


def test_a_failed_swap_leaves_the_folder_untouched(tmp_path, monkeypatch):
    """The second rename (the staging folder into place) fails: the old folder comes
    back as it was, and nothing else is left."""
    out = tmp_path / "o"
    _package_folder(out, {"summary.json": "old"})
    (out / "notes.txt").write_text("mine")
    before = _contents(out)
    folder = OutputFolder(out)
    names = _stage(folder, {"summary.json": "new"})
    real = os.rename

    def rename(src, dst):
        if str(src) == str(folder.staging):
            raise OSError(28, "No space left on device")
        real(src, dst)

    monkeypatch.setattr(output_folder.os, "rename", rename)
    with pytest.raises(OSError, match="No space left"):
        folder.commit(names)
    folder.discard()
    assert not folder.committed and _contents(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_a_signal_during_the_swap_arrives_after_it(tmp_path, monkeypatch):
    """Ctrl-C while the two renames run is held until both are done: the folder is the
    new run's, and the interrupt then says so (``committed``)."""
    out = tmp_path / "o"
    _package_folder(out, {"summary.json": "old"})
    folder = OutputFolder(out)
    names = _stage(folder, {"summary.json": "new"})
    real = os.rename

    def rename(src, dst):
        os.kill(os.getpid(), signal.SIGINT)  # between the two renames
        real(src, dst)

    monkeypatch.setattr(output_folder.os, "rename", rename)
    with pytest.raises(KeyboardInterrupt):
        folder.commit(names)
    assert folder.committed and _contents(out)["summary.json"] == "new"
    folder.discard()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_a_folder_the_package_did_not_write_is_refused_unless_overwritten(tmp_path):
    out = tmp_path / "theirs"
    out.mkdir()
    (out / "summary.json").write_text("the user's")
    with pytest.raises(ValueError, match=rf"^--out {out} holds files the package did not "
                                         rf"write \(it has no {MANIFEST}\): choose another "
                                         "folder or pass --overwrite$"):
        OutputFolder(out)
    assert _contents(out) == {"summary.json": "the user's"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["theirs"]
    folder = OutputFolder(out, overwrite=True)
    folder.commit(_stage(folder, {"summary.json": "the run's"}))
    assert _contents(out)["summary.json"] == "the run's"
    OutputFolder(tmp_path / "empty_is_fine").discard()
    (tmp_path / "empty").mkdir()
    OutputFolder(tmp_path / "empty").discard()


def test_the_current_folder_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for out in (".", tmp_path, tmp_path.parent):
        with pytest.raises(ValueError, match="is the current folder or one above it"):
            OutputFolder(out, overwrite=True)


def test_staging_folders_of_killed_runs_are_removed_by_the_next_run(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    killed = tmp_path / f"{STAGING_PREFIX}{dead}-abc123"
    live = tmp_path / f"{STAGING_PREFIX}{os.getppid()}-def456"  # pytest's parent runs
    for path in (killed, live):
        path.mkdir()
        (path / "summary.json").write_text("partial")
    folder = OutputFolder(tmp_path / "o")
    assert not killed.exists() and live.exists()
    folder.discard()


def test_a_run_into_a_folder_the_package_did_not_write_is_refused_in_one_line(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "summary.json").write_text("the user's")
    proc = subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", "run", "--scenario",
                           "paper-ideal", "--duration", "0.02", "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 1 and "simulating" not in proc.stdout
    assert proc.stderr.strip() == (f"pathfollow-drake: error: --out {out} holds files the "
                                   f"package did not write (it has no {MANIFEST}): choose "
                                   "another folder or pass --overwrite")
    proc = subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", "run", "--scenario",
                           "paper-ideal", "--duration", "0.02", "--out", str(out),
                           "--overwrite"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "summary.json").read_text())["scenario"] == "paper-ideal"
