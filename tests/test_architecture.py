"""The tree is the block diagram: the package's imports, read from its code, have no
circle and go one way down the layers of ``docs/_ext/architecture.py`` (the
architecture page draws the same graph); old module paths still import."""

import importlib
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
import architecture  # noqa: E402


def test_the_package_has_no_import_circle():
    assert architecture.cycles(architecture.import_graph()) == []


def test_every_import_goes_down_the_layers():
    assert architecture.against_layers(architecture.import_graph()) == []


def test_every_subpackage_is_in_one_layer():
    tops = {p.name for p in architecture.PACKAGE.iterdir()
            if p.is_dir() and (p / "__init__.py").exists()}
    listed = [name for layer in architecture.LAYERS for name in layer]
    assert sorted(listed) == sorted(tops) and len(set(listed)) == len(listed)
    loose = sorted(p.name for p in architecture.PACKAGE.glob("*.py"))
    assert loose == ["__init__.py", "_moved.py"]  # everything else lives in a block


def test_the_checks_find_a_circle_and_an_upward_import():
    """The same checks on a graph with the two faults of the flat layout: a circle
    through four modules and a robot module importing from run."""
    p = "pathfollow_drake."
    graph = {p + "robot.limits": {p + "run.results"}, p + "run.results": {p + "scenario.x"},
             p + "scenario.x": {p + "plants.y"}, p + "plants.y": {p + "robot.limits"}}
    assert architecture.cycles(graph) == [sorted(graph)]
    assert architecture.against_layers(graph) == [
        "pathfollow_drake.robot.limits -> pathfollow_drake.run.results"]


def test_imports_inside_functions_count():
    """An import in a function body (lazy, to keep start-up quick) is an edge too."""
    graph = architecture.import_graph()
    # run_item imports the simulation when it runs
    assert "pathfollow_drake.run.simulation" in graph["pathfollow_drake.study.items"]


def test_every_kernel_file_is_known_to_the_kernel_cache():
    """The stale-cache guard stamps the files named ``*kernels.py`` and
    ``common/numerics.py``: every file with a numba kernel must be one of them."""
    from pathfollow_drake.common.kernel_cache import kernel_files

    with_kernels = sorted(p for p in architecture.PACKAGE.rglob("*.py")
                          if "@njit" in p.read_text() and p.name != "kernel_cache.py")
    assert with_kernels == kernel_files()


@pytest.mark.filterwarnings("ignore:pathfollow_drake\\.\\w+ moved to:DeprecationWarning")
@pytest.mark.parametrize("old, name", [
    ("simulation", "simulate"), ("simulation", "_build"), ("simulation", "simulate_many"),
    ("kernels", "kinematic_plan"), ("kernels", "path_state"), ("kernels", "PLAN_OK"),
    ("multibody_plant", "check_wheel_loop"), ("multibody_plant", "add_multibody_robot"),
    ("scenarios", "GainsConfig"), ("limits", "LimitsConfig"), ("figures", "plot_study"),
    ("figures", "plot_path"), ("laws", "as_gain_matrix"), ("plants", "ContactPlantConfig"),
    ("path_following", "ControllerGains"), ("results", "RunWarning"), ("cli", "main"),
])
def test_an_old_module_path_imports_the_same_object(old, name):
    module = importlib.import_module(f"pathfollow_drake.{old}")
    moved = {m.__name__: m for m in map(importlib.import_module, (
        "pathfollow_drake.run.simulation", "pathfollow_drake.study",
        "pathfollow_drake.systems.planner.kernels", "pathfollow_drake.paths.kernels",
        "pathfollow_drake.plants.contact", "pathfollow_drake.scenario",
        "pathfollow_drake.robot.limits", "pathfollow_drake.run.figures",
        "pathfollow_drake.systems.gains", "pathfollow_drake.plants",
        "pathfollow_drake.common.errors", "pathfollow_drake.cli"))}
    assert any(getattr(m, name, None) is getattr(module, name) for m in moved.values())


def test_an_old_module_path_warns_once_naming_the_new_one():
    code = textwrap.dedent("""
        import warnings
        warnings.simplefilter("always")
        with warnings.catch_warnings(record=True) as caught:
            from pathfollow_drake.simulation import simulate
            from pathfollow_drake.simulation import build_diagram
            import pathfollow_drake.simulation
        print(len(caught), caught[0].category.__name__, caught[0].message)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split(maxsplit=2)
    assert out[:2] == ["1", "DeprecationWarning"]
    assert out[2].startswith("pathfollow_drake.simulation moved to pathfollow_drake.run.simulation")


def test_new_paths_import_without_a_deprecation_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        import pathfollow_drake

        for name in pathfollow_drake.__all__:
            getattr(pathfollow_drake, name)
