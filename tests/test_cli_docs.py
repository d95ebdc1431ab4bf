"""The command line's listing of the named scenarios, the Meshcat viewer kept open
after a run, Drake's half-space message filtered, and a study that says when its
duration is shorter than the loop's transient."""

import logging
import math
import os
import pty
import select
import subprocess
import sys
import time

import pandas as pd
import pytest

from pathfollow_drake import list_scenarios
from pathfollow_drake.cli import catalog
from pathfollow_drake.common.drake_logging import (
    HALF_SPACE_MESSAGE,
    drake_messages_filtered,
    filter_package_messages,
)
from pathfollow_drake.study import Study, list_studies
from pathfollow_drake.study.table import _transient_note


def cli(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", *args],
                          capture_output=True, text=True, timeout=300, **kwargs)


def test_scenarios_lists_every_named_scenario_and_study_with_a_line():
    assert set(catalog.SCENARIOS) == set(list_scenarios())
    assert set(catalog.STUDIES) == set(list_studies())
    proc = cli("scenarios")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    for name in [*list_scenarios(), *list_studies()]:
        (line,) = [ln for ln in lines if ln.split()[:1] == [name]]
        description = line.split(None, 1)[1]
        assert len(description) > 10 and len(line) <= 100, line


def test_meshcat_without_a_terminal_does_not_wait(tmp_path):
    t0 = time.monotonic()
    proc = cli("run", "--scenario", "paper-ideal", "--duration", "0.05", "--meshcat",
               "--out", str(tmp_path / "out"), stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, proc.stderr
    assert "results in" in proc.stdout and "press Enter" not in proc.stdout
    assert time.monotonic() - t0 < 120


def _read_until(fd, text, timeout):
    seen, end = "", time.monotonic() + timeout
    while text not in seen and time.monotonic() < end:
        ready, _, _ = select.select([fd], [], [], 0.5)
        if ready:
            try:
                seen += os.read(fd, 4096).decode(errors="replace")
            except OSError:
                break
    return seen


def test_meshcat_on_a_terminal_waits_for_enter(tmp_path):
    """On a terminal the viewer stays open after the results are written, says so when
    the run starts, and the program ends when Enter is pressed."""
    main, child = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "pathfollow_drake.cli", "run",
                             "--scenario", "paper-ideal", "--duration", "0.05", "--meshcat",
                             "--out", str(tmp_path / "out")],
                            stdin=child, stdout=child, stderr=child, close_fds=True)
    os.close(child)
    try:
        seen = _read_until(main, "press Enter or Ctrl-C to exit", 240)
        assert "stays open after the run until you press Enter or Ctrl-C" in seen, seen
        assert "press Enter or Ctrl-C to exit" in seen, seen
        assert (tmp_path / "out" / "summary.json").is_file()  # results already in place
        time.sleep(1.0)
        assert proc.poll() is None  # still serving the viewer
        os.write(main, b"\n")
        assert proc.wait(timeout=60) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(main)


def test_half_space_message_is_dropped_and_nothing_else():
    drake = logging.getLogger("drake")
    seen = []

    class Keep(logging.Handler):
        def emit(self, record):
            seen.append(record.getMessage())

    handler = Keep()
    drake.addHandler(handler)
    try:
        with drake_messages_filtered():
            drake.warning(HALF_SPACE_MESSAGE + " for deformable contact; ...")
            drake.warning("another message")
        drake.warning(HALF_SPACE_MESSAGE + " outside the block")
    finally:
        drake.removeHandler(handler)
    assert seen == ["another message", HALF_SPACE_MESSAGE + " outside the block"]
    filter_package_messages()
    filter_package_messages()
    assert sum(type(f).__name__ == "PackageMessageFilter" for f in drake.filters) == 1


def test_contact_run_does_not_print_drakes_half_space_message(tmp_path):
    proc = cli("run", "--scenario", "paper-contact", "--duration", "0.01", "--out",
               str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    assert "half spaces" not in proc.stdout + proc.stderr


def _rows(final, late, converged):
    return pd.DataFrame({"final_e_xi": final, "max_e_xi_after_transient": late,
                         "converged": converged})


def test_transient_note_only_when_the_runs_were_still_converging():
    study = Study(name="s", scenario="paper", duration=2.0)
    falling = _rows([0.03, 0.04, 0.01], [0.2, 0.3, 0.015], [False, False, True])
    note = _transient_note(study, falling)
    assert "2 of 2 runs" in note and "t = 2 s" in note and "t >= 1 s" in note
    assert "\n" not in note
    steady = _rows([0.05, 0.06], [0.055, 0.07], [False, False])  # settled, off the path
    assert _transient_note(study, steady) == ""
    assert _transient_note(study, _rows([0.001], [0.002], [True])) == ""
    assert math.isclose(study.convergence.transient, 0.5)


@pytest.mark.slow
def test_short_study_warns_in_one_line_and_names_every_file(tmp_path):
    from pathfollow_drake.study import DEFINITION, FIGURE, SUMMARY, TABLE

    path = tmp_path / "short.yaml"
    path.write_text("name: short\nscenario: paper\ncount: 2\nduration: 0.5\nlog_rate: 100\n"
                    "variations:\n  - {name: m, parameter: mass_scale, body: link3, "
                    "range: [0.9, 1.1]}\n")
    proc = cli("study", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 0, proc.stderr
    warnings = [ln for ln in proc.stdout.splitlines() if ln.startswith("warning:")]
    assert len(warnings) == 1 and "shorter than the loop's transient" in warnings[0]
    closing = proc.stdout.strip().splitlines()[-1]
    written = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert written == sorted([TABLE, SUMMARY, FIGURE, DEFINITION])
    for name in written:
        assert name in closing, (name, closing)
