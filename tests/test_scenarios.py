"""The named scenarios are the paper's study; scenario files load with their errors."""

import numpy as np
import pytest

from pathfollow_drake import MobileManipulatorModel, list_scenarios, load_scenario
from pathfollow_drake.scenarios import PathConfig, make_path
from pathfollow_drake.simulation import _models


def test_named_scenarios():
    assert list_scenarios() == ["paper", "paper-ideal", "paper-contact", "paper-contact-reduced",
                                "paper-contact-errors"]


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
