"""The same runs on every supported Drake release: the reduced-plant scenarios give the
logs of the committed reference to 1e-9, the contact plant its end-effector path to
1e-6 m.  The reference (``data/drake_versions_reference.json``) was written on one
release by ``python tests/test_drake_versions.py``; CI runs this file on the newest
release and on the oldest (Python 3.11 with Drake 1.51), so both are held to the same
numbers.  The module that knows the differences between releases is tested here too."""

import importlib.metadata
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from pathfollow_drake import load_scenario, simulate
from pathfollow_drake.common import drake_version

DATA = Path(__file__).parent / "data"
REFERENCE = DATA / "drake_versions_reference.json"
#: case -> (scenario, duration s, tolerance, the logs compared)
CASES = {
    "paper": ("paper", 2.0, 1e-9, ("q", "z", "e_xi", "tau")),
    "paper-ideal": ("paper-ideal", 2.0, 1e-9, ("q", "z", "e_xi", "tau")),
    "paper-limited": ("paper-limited", 2.0, 1e-9, ("q", "z", "e_xi", "tau")),
    "vendor": (str(DATA / "vendor_mobile_manipulator.yaml"), 1.0, 1e-9, ("q", "z", "e_xi")),
    "vendor-helix": (str(DATA / "vendor_mobile_manipulator_helix.yaml"), 1.0, 1e-9,
                     ("q", "z", "e_xi")),
    "telescoping": (str(DATA / "vendor_telescoping_arm.yaml"), 1.0, 1e-9, ("q", "z", "e_xi")),
    "paper-contact": ("paper-contact", 1.0, 1e-6, ("p",)),
}
#: samples of each log kept in the reference
SAMPLES = 11


def _logs(case):
    name, duration, _, fields = CASES[case]
    result = simulate(load_scenario(name), duration=duration)
    index = np.linspace(0, result.t.size - 1, SAMPLES).round().astype(int)
    return {"t": result.t[index].tolist(),
            **{f: getattr(result, f)[index].tolist() for f in fields}}


@pytest.mark.filterwarnings("ignore::pathfollow_drake.common.errors.RunWarning")
@pytest.mark.filterwarnings("ignore::pathfollow_drake.robot.ModelFileWarning")  # the files' own
@pytest.mark.parametrize("case", list(CASES))
def test_a_run_gives_the_reference_logs_on_this_release(case):
    reference = json.loads(REFERENCE.read_text())
    expected, tolerance = reference["cases"][case], CASES[case][2]
    got = _logs(case)
    np.testing.assert_array_equal(got["t"], expected["t"])
    for field in CASES[case][3]:
        np.testing.assert_allclose(got[field], expected[field], rtol=0, atol=tolerance,
                                   err_msg=f"{case}: {field} on drake "
                                           f"{importlib.metadata.version('drake')} against "
                                           f"the reference of {reference['drake']}")


def test_the_version_module_reads_the_installed_release():
    major, minor = drake_version.DRAKE_VERSION
    assert f"{major}.{minor}" == ".".join(importlib.metadata.version("drake").split(".")[:2])
    assert (major, minor) >= (1, 51)
    assert drake_version.has_cenic()  # since 1.51


def test_tamsi_is_refused_in_one_line_on_every_release():
    import dataclasses

    scenario = load_scenario("paper-contact")
    scenario.plant.plant_config.discrete_contact_approximation = "tamsi"
    with pytest.raises(ValueError, match=r"'tamsi' is not supported \(deprecated in Drake "
                                         r"1.51, removed in 1.57\): use sap"):
        simulate(dataclasses.replace(scenario), duration=0.01)


if __name__ == "__main__":  # write the reference on this release
    import warnings

    warnings.simplefilter("ignore")
    out = {"drake": importlib.metadata.version("drake"),
           "python": sys.version.split()[0], "cases": {c: _logs(c) for c in CASES}}
    REFERENCE.write_text(json.dumps(out) + "\n")
    print(f"written {REFERENCE} on drake {out['drake']}")
