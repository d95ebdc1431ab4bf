"""The named scenarios are the paper's study; scenario files load with their errors."""

import numpy as np
import pytest

from pathfollow_drake import MobileManipulatorModel, list_scenarios, load_scenario
from pathfollow_drake.run.simulation import _models
from pathfollow_drake.scenario import PathConfig, make_path


def test_named_scenarios():
    assert list_scenarios() == ["paper", "paper-ideal", "line-arc-line", "paper-limited",
                                "paper-contact", "paper-contact-reduced", "paper-contact-errors"]


def test_paper_scenario_is_the_papers_study():
    s = load_scenario("paper")
    assert s.duration == 20.0
    np.testing.assert_allclose(s.q0, [0.5, 0, 0, 0, 0, np.pi / 4, 0.5, -np.pi / 2])  # Eq. 53
    np.testing.assert_array_equal(s.z0, np.zeros(5))
    line = make_path(s.path)  # Eq. 54
    np.testing.assert_allclose(line.frame(0.0).r, [1, 0.1, 0.15])
    np.testing.assert_allclose(line.frame(0.0).T, np.array([1, 1, 0.05]) / np.sqrt(2.0025))
    assert s.desired.speed == 0.1 and s.desired.d2 == 0 and s.desired.d3 == 0  # Eq. 55
    assert s.gains.Kk == [100.0] * 3 and s.gains.Kd == [200.0] * 5
    assert s.gains.K == [10.0] * 5 and s.gains.Lambda == [0.1] * 5
    assert s.controller.boundary_layer == 0.0 and s.controller.sample_rate == 0.0


def test_paper_controller_model_errors():
    """Sec. 7.2: Ip_hat = 5.4 (true 7.52), m3_hat = 33.3, no gravity,
    Q*44 = Q*55 = 0, Coriolis kept."""
    scenario = load_scenario("paper")
    model, nominal = _models(scenario)
    Mk, R, L = model.body_mass("wheel_right"), model.wheel_radius, model.half_track
    Iz_true = model.body_spatial_inertia("platform").Shift([0, 0, R]).CalcRotationalInertia()[2, 2]
    Iz_hat = nominal.body_spatial_inertia("platform").Shift([0, 0, R]).CalcRotationalInertia()[2, 2]
    assert Iz_true + 0.5 * Mk * R**2 + 2 * Mk * L**2 == pytest.approx(7.52, abs=5e-3)
    assert Iz_hat + 0.5 * Mk * R**2 + 2 * Mk * L**2 == pytest.approx(5.4, rel=1e-12)
    assert nominal.body_mass("link3") == pytest.approx(33.3)
    # rotational inertia scaled with the mass (same unit inertia)
    G_true = model.body_spatial_inertia("link3").get_unit_inertia().get_moments()
    G_hat = nominal.body_spatial_inertia("link3").get_unit_inertia().get_moments()
    np.testing.assert_allclose(G_hat, G_true)
    q = np.array(scenario.q0)
    assert np.all(nominal.D_star(q) == 0) and np.any(model.D_star(q) != 0)
    Q = nominal.Q_star(q)
    assert Q[3, 3] == 0 and Q[4, 4] == 0 and Q[2, 2] != 0
    assert not nominal.drop_coriolis
    ideal_model, ideal_nominal = _models(load_scenario("paper-ideal"))
    np.testing.assert_array_equal(ideal_nominal.Q_star(q), ideal_model.Q_star(q))
    np.testing.assert_array_equal(ideal_nominal.D_star(q), ideal_model.D_star(q))


def test_yaml_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("gains: {Kq: [1, 2, 3]}\n")
    with pytest.raises(ValueError, match="Kq"):
        load_scenario(str(bad))
    with pytest.raises(ValueError, match="unknown scenario 'papr'"):
        load_scenario("papr")
    with pytest.raises(ValueError, match="path type 'Spiral' unknown"):
        make_path(PathConfig(type="Spiral"))
    with pytest.raises(ValueError, match="Helix needs center, radius, pitch, turns"):
        make_path(PathConfig(type="Helix"))


def test_model_default_is_models_folder():
    assert MobileManipulatorModel().model_file.parent.name == "models"


def test_line_arc_line_scenario_is_a_chain():
    """The named chain: a 0.2 m line along +X, a quarter circle of 0.3 m to the left, a
    0.4 m line along +Y, checked against the corners worked out by hand."""
    from pathfollow_drake.paths import Chain

    s = load_scenario("line-arc-line")
    path = make_path(s.path)
    assert isinstance(path, Chain)
    assert path.length == pytest.approx(0.2 + 0.3 * np.pi / 2 + 0.4, abs=1e-12)
    np.testing.assert_allclose(path.frame(0.2).r, [1.05, 0.15, 0.45], atol=1e-12)
    arc_end = path.frame(0.2 + 0.3 * np.pi / 2)
    np.testing.assert_allclose(arc_end.r, [1.35, 0.45, 0.45], atol=1e-12)
    np.testing.assert_allclose(arc_end.T, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(path.frame(path.length).r, [1.35, 0.85, 0.45], atol=1e-12)
    assert s.q0 == load_scenario("paper").q0 and s.nominal.overrides == []


def test_chain_from_yaml_file(tmp_path):
    file = tmp_path / "lane_change.yaml"
    file.write_text(
        "path:\n"
        "  type: Chain\n"
        "  start: [1.0, 0.0, 0.4]\n"
        "  heading: [1, 0, 0]\n"
        "  normal_angle: 0.2\n"
        "  pieces:\n"
        "    - {type: Line, length: 0.5}\n"
        "    - {type: Arc, radius: 0.4, angle: 0.5, turn: left}\n"
        "    - {type: Arc, radius: 0.4, angle: 0.5, turn: 1.5707963267948966}\n"
        "    - {type: Helix, radius: 0.2, pitch: 0.1, turns: 0.5, turn: down}\n")
    path = make_path(load_scenario(str(file)).path)
    assert len(path.pieces) == 4 and path.normal_angle == 0.2
    # a lane change (left, then right = pi/2): after the two arcs the heading is +X again
    f = path.frame(0.5 + 2 * 0.4 * 0.5)
    np.testing.assert_allclose(f.T, [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(f.r, [1.5 + 2 * 0.4 * np.sin(0.5), 2 * 0.4 * (1 - np.cos(0.5)), 0.4],
                               atol=1e-12)


@pytest.mark.parametrize("pieces, message", [
    ("[{type: Arc, radius: -1, angle: 1}]", r"chain piece 0 \(Arc\): radius must be positive"),
    ("[{type: Line, length: 1}, {type: Spiral, length: 1}]", "chain piece 1: unknown type"),
    ("[{type: Line, length: 1, angle: 2}]", r"chain piece 0 \(Line\) has no field angle"),
    ("[{type: Arc, radius: 1, angle: 1, turn: sideways}]", "turn must be left, right, up, down"),
])
def test_chain_yaml_errors(tmp_path, pieces, message):
    file = tmp_path / "bad_chain.yaml"
    file.write_text(f"path: {{type: Chain, start: [0, 0, 0.4], heading: [1, 0, 0], "
                    f"pieces: {pieces}}}\n")
    with pytest.raises(ValueError, match=message):
        make_path(load_scenario(str(file)).path)
    with pytest.raises(ValueError, match="Chain needs start, heading, pieces"):
        make_path(PathConfig(type="Chain"))


def test_gains_as_one_number_and_z0_left_out(tmp_path):
    """One number is that gain on every joint and z0 left out is zeros: the same run, bit
    for bit, as the paper's lists."""
    import dataclasses

    from pathfollow_drake import simulate
    from pathfollow_drake.scenario import GainsConfig

    yaml_file = tmp_path / "scalar.yaml"
    yaml_file.write_text("gains: {Kk: 100, Kd: 200, K: 10, Lambda: 0.1}\n"
                         "robot: {wheel_radius: 0.075, locked_joints: {}}\n")
    scalar = load_scenario(str(yaml_file))
    assert scalar.z0 is None and scalar.gains == GainsConfig(Kk=100, Kd=200, K=10, Lambda=0.1)
    assert scalar.robot.wheel_radius == 0.075
    lists = dataclasses.replace(load_scenario("paper-ideal"), name="custom")
    np.testing.assert_array_equal(lists.z0, np.zeros(5))
    a = simulate(scalar, duration=0.1)
    b = simulate(lists, duration=0.1)
    for name in ("q", "z", "tau", "sigma", "e_xi"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    bad = tmp_path / "bad.yaml"
    bad.write_text("gains: {Lambda: [1, 2]}\n")
    with pytest.raises(ValueError, match="gains.Lambda must have 5 entries"):
        simulate(str(bad), duration=0.1)


def test_robot_fields_in_yaml(tmp_path):
    yaml_file = tmp_path / "robot.yaml"
    yaml_file.write_text("robot: {base_body: base_link, wheel_radius: 0.0613,\n"
                         "        locked_joints: {head_tilt_joint: 0.3, bellows_joint: 0.1}}\n"
                         "nominal: {drop_damping: true}\n")
    scenario = load_scenario(str(yaml_file))
    assert scenario.robot.locked_joints == {"head_tilt_joint": 0.3, "bellows_joint": 0.1}
    assert scenario.robot.wheel_radius == 0.0613 and scenario.nominal.drop_damping


def test_a_key_given_twice_is_refused_naming_both_lines(tmp_path):
    """YAML keeps the last of two equal keys without a word; the loader refuses them."""
    path = tmp_path / "twice.yaml"
    path.write_text("name: twice\nduration: 1.0\ngains: {Kd: 100}\nduration: 2.0\n")
    with pytest.raises(ValueError, match=rf"^scenario file {path}: key 'duration' given twice "
                                         r"\(lines 2 and 4\)$"):
        load_scenario(str(path))
    nested = tmp_path / "nested.yaml"
    nested.write_text("name: nested\ngains:\n  Kd: 100\n  Kd: 200\n")
    with pytest.raises(ValueError, match=r"key 'Kd' given twice \(lines 3 and 4\)"):
        load_scenario(str(nested))


def test_aliases_that_expand_beyond_the_bound_are_refused_before_expanding(tmp_path):
    """A 2 kB file whose aliases double 30 times (a billion values) is refused from the
    composed nodes in well under a second, naming the bound; a file with a few aliases
    loads as usual."""
    import time

    from pathfollow_drake.common.yaml_files import MAX_EXPANDED_VALUES

    lines = ["  a0: &a0 [[0, 0, 0], [1, 1, 1]]"]
    lines += [f"  a{i}: &a{i} [*a{i - 1}, *a{i - 1}]" for i in range(1, 31)]
    path = tmp_path / "bomb.yaml"
    path.write_text("name: bomb\nextra:\n" + "\n".join(lines) + "\n")
    start = time.monotonic()
    with pytest.raises(ValueError, match=rf"expands to more than {MAX_EXPANDED_VALUES:,} "
                                         "values through its aliases"):
        load_scenario(str(path))
    assert time.monotonic() - start < 1.0
    fine = tmp_path / "fine.yaml"
    fine.write_text("name: fine\ndesired: &d {speed: 0.05}\n")
    assert load_scenario(str(fine)).desired.speed == 0.05
