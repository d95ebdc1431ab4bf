"""Live tuning: Meshcat sliders set the gains of a running loop, the push button drives
the plant's disturbance, the stop button ends the run."""

import copy
import dataclasses

import msgpack
import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource, VectorLogSink
from pydrake.trajectories import PiecewisePolynomial

from pathfollow_drake import (
    BishopPathSource,
    KinematicPlanner,
    MobileManipulatorPlant,
    SlidingModeController,
    desired_profile,
    load_scenario,
    simulate,
)
from pathfollow_drake.plants import KinematicPlantConfig
from pathfollow_drake.robot.limits import JointLimitOverride, LimitsConfig
from pathfollow_drake.run import configure_integrator
from pathfollow_drake.run.simulation import _build, _models
from pathfollow_drake.scenario import make_path
from pathfollow_drake.visualization import DEFAULT_PUSH, TUNABLES


@pytest.fixture(scope="module")
def meshcat():
    params = MeshcatParams()
    params.port = 0
    params.host = "localhost"
    return Meshcat(params)


def variant(name="paper", **changes):
    scenario = load_scenario(name)
    for section, fields in changes.items():
        if isinstance(fields, dict):
            section_copy = copy.deepcopy(getattr(scenario, section))
            for key, value in fields.items():
                setattr(section_copy, key, value)
            fields = section_copy
        scenario = dataclasses.replace(scenario, **{section: fields})
    return scenario


def start(scenario, meshcat=None, tuning=True, log_rate=200.0, tunable_profile=None):
    """A built loop and its initialized simulator (tuning attached)."""
    built = _build(scenario, meshcat=meshcat, tuning=tuning, log_rate=log_rate,
                   tunable_profile=tunable_profile)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    configure_integrator(simulator, scenario)
    if tuning:
        built.tuning.attach(context)
    return built, simulator, context


def logs(built, context, name):
    log = built.loggers[name].FindLog(context)
    return log.sample_times(), log.data().T


def click(meshcat, name):
    """What the browser sends when a button is clicked."""
    meshcat._InjectWebsocketMessage(msgpack.packb({"type": "button", "name": name}))


KINEMATIC = {"plant": KinematicPlantConfig(), "gains": {"Kk": [2.0, 2.0, 2.0]}}


def test_controls_appear_with_the_gains_as_starting_values(meshcat):
    scenario = load_scenario("paper")
    built, _, _ = start(scenario, meshcat)
    # every slider but the orientation gain's (no orientation task)
    assert built.tuning.slider_names == [t.name for t in TUNABLES if t.name != "Ko"]
    assert set(meshcat.GetButtonNames()) >= {"push", "stop"}
    g = scenario.gains
    d = scenario.desired
    for name, value in (("Kk", g.Kk[0]), ("Kd", g.Kd[0]), ("K", g.K[0]),
                        ("Lambda", g.Lambda[0]), ("boundary_layer", 0.0),
                        ("v_d", d.speed), ("d2_d", d.d2), ("d3_d", d.d3)):
        assert meshcat.GetSliderValue(name) == pytest.approx(value, rel=1e-12)
    # a kinematic loop has no sliding-mode gains and no disturbance input
    built, _, _ = start(variant(**KINEMATIC), meshcat)
    assert built.tuning.slider_names == ["Kk", "v_d", "d2_d", "d3_d"]
    assert built.tuning.push_force is None
    assert "push" not in meshcat.GetButtonNames()


def test_ko_slider_sets_the_decay_rate_of_the_orientation_error(meshcat):
    """The vendor-style robot holding its gripper down on the kinematic plant: its
    orientation error decays as exp(-Ko t) with the scenario's Ko = 5, then, from the
    slider's read, as exp(-1 (t - t_r))."""
    import warnings
    from pathlib import Path as FilePath

    scenario = load_scenario(str(FilePath(__file__).parent / "data"
                                 / "vendor_mobile_manipulator_line_down.yaml"))
    scenario = dataclasses.replace(scenario, plant=KinematicPlantConfig())
    scenario.limits.enforce = False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        built, simulator, context = start(scenario, meshcat, log_rate=1000.0)
    assert "Ko" in built.tuning.slider_names
    assert meshcat.GetSliderValue("Ko") == pytest.approx(5.0, rel=1e-12)
    built.tuning.advance_to(simulator, 0.22)
    meshcat.SetSliderValue("Ko", 1.0)
    built.tuning.advance_to(simulator, 0.6)
    t, e_R = logs(built, context, "e_R")
    e_R = e_R[:, 0]
    t_read = 5 * built.tuning.period  # the first read after the change, 0.25 s
    i_read = int(np.argmin(np.abs(t - t_read)))
    assert abs(t[i_read] - t_read) < 1e-9
    before, after = t <= t_read, t >= t_read
    np.testing.assert_allclose(e_R[before], e_R[0] * np.exp(-5.0 * t[before]), rtol=1e-4)
    np.testing.assert_allclose(e_R[after], e_R[i_read] * np.exp(-1.0 * (t[after] - t_read)),
                               rtol=1e-4)


def test_kk_slider_sets_the_decay_rate_of_the_kinematic_level(meshcat):
    """Theorem 1 on each side of a live change: e_xi = e_xi(t_r) exp(-Kk (t - t_r))."""
    built, simulator, context = start(variant(**KINEMATIC), meshcat, log_rate=1000.0)
    planner = built.controller.planner
    period = built.tuning.period
    built.tuning.advance_to(simulator, 0.52)
    meshcat.SetSliderValue("Kk", 8.0)
    built.tuning.advance_to(simulator, 0.54)  # the next read is at 0.55
    np.testing.assert_array_equal(planner.get_gain(planner.GetMyContextFromRoot(context),
                                                   "Kk"), 2.0 * np.eye(3))
    built.tuning.advance_to(simulator, 0.56)
    np.testing.assert_array_equal(planner.get_gain(planner.GetMyContextFromRoot(context),
                                                   "Kk"), 8.0 * np.eye(3))
    built.tuning.advance_to(simulator, 1.2)
    t, e = logs(built, context, "e_xi")
    t_read = 11 * period
    i_read = int(np.argmin(np.abs(t - t_read)))
    assert abs(t[i_read] - t_read) < 1e-9
    assert np.linalg.norm(e[i_read]) > 0.01
    for t_check in (0.1, 0.3, 0.5, t_read):
        i = int(np.argmin(np.abs(t - t_check)))
        predicted = e[0] * np.exp(-2.0 * t[i])
        assert np.linalg.norm(e[i] - predicted) <= 1e-3 * np.linalg.norm(predicted), t_check
    for t_check in (0.6, 0.8, 1.0, 1.2):
        i = int(np.argmin(np.abs(t - t_check)))
        predicted = e[i_read] * np.exp(-8.0 * (t[i] - t[i_read]))
        assert np.linalg.norm(e[i] - predicted) <= 1e-3 * np.linalg.norm(predicted), t_check


@pytest.mark.parametrize("case", ["kinematic_at_start", "kinematic_mid_run", "dynamic_mid_run"])
def test_live_change_equals_a_change_made_by_other_means(meshcat, case):
    """A slider change read at t_r gives the trajectory of a loop without tuning whose
    gains are those values from the start (t_r = 0) or set in its context at t_r.  Both
    draw in Meshcat, whose publish times cut the integrator's steps alike."""
    if case.startswith("kinematic"):
        scenario, changes, t_read, t_end = variant(**KINEMATIC), {"Kk": 8.0}, 0.0, 0.6
        if case == "kinematic_mid_run":
            t_read = 0.3
    else:
        scenario, t_read, t_end = load_scenario("paper-ideal"), 0.2, 0.45
        changes = {"Kd": 120.0, "K": 4.0, "Lambda": 2.0, "boundary_layer": 0.01, "Kk": 60.0}
    built, simulator, context = start(scenario, meshcat)
    if t_read > 0:  # a read at t_read is handled at the start of the next step
        built.tuning.advance_to(simulator, t_read)
    for name, value in changes.items():
        meshcat.SetSliderValue(name, value)
    built.tuning.advance_to(simulator, t_end)

    if t_read == 0.0:  # the reference is built with the new gains
        gains = dataclasses.replace(scenario.gains, **{k: [v] * 3 for k, v in changes.items()})
        reference = dataclasses.replace(scenario, gains=gains)
        ref, ref_simulator, ref_context = start(reference, meshcat, tuning=False)
    else:  # the reference has no tuning system; its gains are set between two AdvanceTo
        ref, ref_simulator, ref_context = start(scenario, meshcat, tuning=False)
        ref_simulator.AdvanceTo(t_read)
        for name, value in changes.items():
            system = ref.controller.planner if name == "Kk" else ref.controller.controller
            system.set_gain(system.GetMyMutableContextFromRoot(ref_context), name, value)
    ref_simulator.AdvanceTo(t_end)
    for name in ("state", "e_xi", "z_ref") + (("tau", "sigma") if "tau" in ref.loggers else ()):
        t, live = logs(built, context, name)
        t_ref, expected = logs(ref, ref_context, name)
        np.testing.assert_array_equal(t, t_ref)
        after = t > t_read  # the sample at t_read is published before the read
        assert np.any(after[:-1] != after[1:])
        np.testing.assert_allclose(live[after], expected[after], rtol=0, atol=1e-9,
                                   err_msg=name)
    # the change matters: with the old gains the loop ends elsewhere
    plain, plain_simulator, plain_context = start(scenario, tuning=False)
    plain_simulator.AdvanceTo(t_end)
    _, old = logs(plain, plain_context, "state")
    _, live = logs(built, context, "state")
    assert np.max(np.abs(old[-1] - live[-1])) > 1e-4


def test_sliding_mode_gains_live_follow_lyapunov_and_eq35(meshcat):
    """Exact model: V = sigma^T Q* sigma / 2 obeys V' = -sigma^T (Kd sigma + K sat(sigma /
    phi)) (Eq. 34 with Property 1) with the gains set live, and sigma = e_z + Lambda e
    (Eq. 35) with the new Lambda."""
    scenario = variant("paper-ideal", controller={"boundary_layer": 0.05},
                       simulator={"max_step_size": 2.5e-4})
    built, simulator, context = start(scenario, meshcat, log_rate=4000.0)
    built.tuning.advance_to(simulator, 0.2)
    new = {"Kd": 60.0, "K": 20.0, "Lambda": 2.0, "boundary_layer": 0.02}
    for name, value in new.items():
        meshcat.SetSliderValue(name, value)
    smc = built.controller.controller
    built.tuning.advance_to(simulator, 0.3)
    smc_context = smc.GetMyContextFromRoot(context)
    e = smc_context.get_continuous_state_vector().CopyToVector()
    x = built.plant.GetOutputPort("state").Eval(built.plant.GetMyContextFromRoot(context))
    z_ref = built.controller.GetOutputPort("z_ref").Eval(
        built.controller.GetMyContextFromRoot(context))
    sigma = smc.GetOutputPort("sigma").Eval(smc_context)
    np.testing.assert_allclose(sigma, x[8:] - z_ref + 2.0 * e, rtol=0, atol=1e-12)  # Eq. 35
    assert np.linalg.norm(sigma - (x[8:] - z_ref + 0.1 * e)) > 1.0  # not the old Lambda
    built.tuning.advance_to(simulator, 0.5)

    model = built.model
    t, state = logs(built, context, "state")
    _, sig = logs(built, context, "sigma")
    V = np.array([0.5 * s @ model.Q_star(x[:8]) @ s for x, s in zip(state, sig)])
    power = np.einsum("ij,ij->i", sig, new["Kd"] * sig + new["K"] * np.clip(
        sig / new["boundary_layer"], -1, 1))
    for t0, t1 in ((0.21, 0.25), (0.25, 0.3), (0.3, 0.4), (0.4, 0.5)):
        i0, i1 = (int(np.argmin(np.abs(t - tt))) for tt in (t0, t1))
        dissipated = np.trapezoid(power[i0:i1 + 1], t[i0:i1 + 1])
        assert dissipated > 0
        np.testing.assert_allclose(V[i0] - V[i1], dissipated, rtol=2e-2, err_msg=str(t0))


def test_push_button_disturbs_the_plant_and_the_loop_reconverges(meshcat):
    """Each click: a half-sine pulse of peak |DEFAULT_PUSH| for push_duration at the
    plant's disturbance input; the end-effector returns to the unpushed course."""
    scenario = load_scenario("paper-ideal")
    built, simulator, context = start(scenario, meshcat)
    tuning = built.tuning
    built.tuning.advance_to(simulator, 0.51)
    click(meshcat, "push")
    t_push = 0.55  # the next read
    built.tuning.advance_to(simulator, 0.65)
    plant_input = built.plant.GetInputPort("disturbance").Eval(
        built.plant.GetMyContextFromRoot(context))
    peak = np.asarray(DEFAULT_PUSH)
    np.testing.assert_allclose(plant_input, peak * np.sin(np.pi * 0.1 / tuning.push_duration),
                               rtol=1e-12)
    built.tuning.advance_to(simulator, 1.8)
    t, d = logs(built, context, "disturbance")
    expected = np.zeros_like(d)
    active = (t >= t_push) & (t <= t_push + tuning.push_duration)
    expected[active] = np.outer(np.sin(np.pi * (t[active] - t_push) / tuning.push_duration),
                                peak)
    np.testing.assert_allclose(d, expected, rtol=0, atol=1e-9)
    assert np.all(np.abs(d) <= np.abs(peak) + 1e-12)
    assert np.max(np.abs(d)) == pytest.approx(np.max(peak), rel=1e-3)
    assert active.sum() == pytest.approx(tuning.push_duration * 200, abs=1)

    ref, ref_simulator, ref_context = start(scenario, meshcat, tuning=False)
    ref_simulator.AdvanceTo(1.8)
    _, p = logs(built, context, "p")
    _, p_ref = logs(ref, ref_context, "p")
    deviation = np.linalg.norm(p - p_ref, axis=1)
    assert np.all(deviation[t <= t_push] < 1e-9)
    worst = deviation.max()
    assert worst > 0.01  # a visible shove (about 2 cm)
    assert t[np.argmax(deviation)] < t_push + 0.4
    assert deviation[-1] < 0.05 * worst  # back on course (Theorem 2)


def test_stop_button_ends_the_run(meshcat):
    built, simulator, context = start(variant(**KINEMATIC), meshcat)
    assert not built.tuning.advance_to(simulator, 0.12)
    click(meshcat, "stop")
    assert built.tuning.advance_to(simulator, 1.0)  # stopped at the next read
    assert context.get_time() == pytest.approx(0.15, abs=1e-12)
    t, _ = logs(built, context, "e_xi")
    assert t[-1] == pytest.approx(0.15, abs=1e-12)


def test_tuning_needs_a_meshcat_and_only_the_run_writes_gains(meshcat):
    """The tuning system's own events write nothing: a slider moved while a plain
    ``AdvanceTo`` runs changes no gain; the run's reads (``advance_to``) set it."""
    with pytest.raises(ValueError, match="live tuning needs a meshcat"):
        _build(load_scenario("paper"), tuning=True)
    built = _build(variant(**KINEMATIC), meshcat=meshcat, tuning=True)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    planner = built.controller.planner
    meshcat.SetSliderValue("Kk", 5.0)
    simulator.AdvanceTo(0.1)
    np.testing.assert_array_equal(
        planner.get_gain(planner.GetMyContextFromRoot(context), "Kk"), 2.0 * np.eye(3))
    built.tuning.advance_to(simulator, 0.2)  # read at 0.1 (not yet read), 0.15, 0.2
    np.testing.assert_array_equal(
        planner.get_gain(planner.GetMyContextFromRoot(context), "Kk"), 5.0 * np.eye(3))


# ------------------------------------------------------------ the desired speed and offsets
#: rate limits 10 % below the largest rates of the kinematic loop's first 0.8 s: the
#: planner scales its progress (kappa < 1) and carries (tau, kappa)
RATE_LIMITED = {"limits": LimitsConfig(joints=[
    JointLimitOverride(name, velocity=v) for name, v in
    (("wheel_right_joint", 0.14), ("wheel_left_joint", 0.24), ("q1", 0.8), ("q2", 0.55),
     ("q3", 0.6))])}


def s_desired(built, context):
    """``s_d`` from the logs: ``xi - e_xi``."""
    t, xi = logs(built, context, "xi")
    _, e = logs(built, context, "e_xi")
    return t, xi[:, 0] - e[:, 0]


@pytest.mark.parametrize("limited", [False, True], ids=["unlimited", "rate_limited"])
def test_speed_slider_at_zero_stops_s_d(meshcat, limited):
    """v_d = 0 from code: s_d follows the profile s0 + v_d t up to the read, then stays
    at the value it had there (continuous, constant); with limits too, through the
    planner's (tau, kappa)."""
    scenario = variant(**KINEMATIC)
    if limited:
        scenario = dataclasses.replace(scenario, **RATE_LIMITED)
    built, simulator, context = start(scenario, meshcat)
    planner = built.controller.planner
    planner_context = planner.GetMyContextFromRoot(context)
    assert planner.get_gain(planner_context, "v_d") == scenario.desired.speed
    built.tuning.advance_to(simulator, 0.32)
    meshcat.SetSliderValue("v_d", 0.0)
    built.tuning.advance_to(simulator, 0.34)
    assert planner.get_gain(planner_context, "v_d") == scenario.desired.speed
    built.tuning.advance_to(simulator, 0.36)  # the read at 0.35 has set it
    assert planner.get_gain(planner_context, "v_d") == 0.0
    built.tuning.advance_to(simulator, 0.8)
    t, s_d = s_desired(built, context)
    t_read = 7 * built.tuning.period
    before, after = t <= t_read + 1e-12, t >= t_read - 1e-12
    assert after.sum() > 80
    if limited:
        kappa = logs(built, context, "progress_scale")[1][:, 0]
        assert kappa[before].min() < 0.9  # the progress scaling was at work
        # the profile waits while the feedback needs every rate, then moves on
        assert np.all(np.diff(s_d[before]) >= 0) and s_d[before][-1] > s_d[0] + 0.01
    else:
        np.testing.assert_allclose(s_d[before], built.s0 + scenario.desired.speed * t[before],
                                   rtol=0, atol=1e-12)  # Eq. 55
    stopped = s_d[np.argmin(np.abs(t - t_read))]
    assert stopped > built.s0 + 0.01
    np.testing.assert_allclose(s_d[after], stopped, rtol=0, atol=1e-12)


def test_offset_slider_moves_the_end_effector_with_exp_minus_Kk_t(meshcat):
    """A new d2_d read at t_r: xi_d jumps there, and d2 goes to it as
    d2(t) - d2_d = (d2(t_r) - d2_d) exp(-Kk (t - t_r)) (Theorem 1); s_d is untouched."""
    scenario = variant(**KINEMATIC)
    built, simulator, context = start(scenario, meshcat, log_rate=1000.0)
    built.tuning.advance_to(simulator, 0.52)
    meshcat.SetSliderValue("d2_d", 0.05)
    built.tuning.advance_to(simulator, 2.0)
    planner = built.controller.planner
    d2_d = planner.get_gain(planner.GetMyContextFromRoot(context), "d2_d")
    assert d2_d == pytest.approx(0.05, abs=1e-12)
    t, xi = logs(built, context, "xi")
    _, e = logs(built, context, "e_xi")
    t_read = 11 * built.tuning.period
    i_read = int(np.argmin(np.abs(t - t_read)))
    assert abs(t[i_read] - t_read) < 1e-9
    gap = xi[i_read, 1] - d2_d  # the new offset error, from the path source's d2
    assert abs(gap) > 0.04
    Kk = 2.0
    for t_check in (0.6, 0.8, 1.0, 1.5, 2.0):
        i = int(np.argmin(np.abs(t - t_check)))
        predicted = gap * np.exp(-Kk * (t[i] - t_read))
        assert abs(e[i, 1] - predicted) <= 1e-3 * abs(predicted), t_check
        assert abs(xi[i, 1] - d2_d - predicted) <= 1e-3 * abs(predicted), t_check
    _, s_d = s_desired(built, context)
    np.testing.assert_allclose(s_d, built.s0 + scenario.desired.speed * t, rtol=0, atol=1e-12)


@pytest.mark.parametrize("case", ["dynamic", "kinematic_rate_limited"])
def test_live_speed_change_equals_a_change_made_by_other_means(meshcat, case):
    """v_d (and d3_d) moved at t_r give the trajectory of a loop without tuning whose
    planner parameters are set in its context at t_r, to 1e-9."""
    if case == "dynamic":
        scenario, t_read, t_end = load_scenario("paper-ideal"), 0.2, 0.45
        changes = {"v_d": 0.3, "d3_d": 0.02}
    else:
        scenario = dataclasses.replace(variant(**KINEMATIC), **RATE_LIMITED)
        t_read, t_end, changes = 0.3, 0.8, {"v_d": 0.04}  # slower: the limits allow it
    built, simulator, context = start(scenario, meshcat)
    built.tuning.advance_to(simulator, t_read)
    for name, value in changes.items():
        meshcat.SetSliderValue(name, value)
    built.tuning.advance_to(simulator, t_end)

    ref, ref_simulator, ref_context = start(scenario, meshcat, tuning=False,
                                            tunable_profile=True)
    ref_simulator.AdvanceTo(t_read)
    planner = ref.controller.planner
    for name, value in changes.items():
        planner.set_gain(planner.GetMyMutableContextFromRoot(ref_context), name, value)
    ref_simulator.AdvanceTo(t_end)
    names = ("state", "xi", "e_xi", "z_ref") + (("tau", "sigma") if "tau" in ref.loggers
                                                else ("progress_scale",))
    for name in names:
        t, live = logs(built, context, name)
        t_ref, expected = logs(ref, ref_context, name)
        np.testing.assert_array_equal(t, t_ref)
        after = t > t_read
        assert np.any(after[:-1] != after[1:])
        np.testing.assert_allclose(live[after], expected[after], rtol=0, atol=1e-9,
                                   err_msg=name)
    # the change matters: s_d runs at another rate from t_read on, continuous there
    plain, plain_simulator, plain_context = start(scenario, tuning=False)
    plain_simulator.AdvanceTo(t_end)
    t, s_live = s_desired(built, context)
    _, s_plain = s_desired(plain, plain_context)
    i_read = int(np.argmin(np.abs(t - t_read)))
    # the plain run draws nothing in Meshcat, so its steps end elsewhere; with rate
    # limits the planner's hard bounds switch joints in and out of the solution, which
    # turns those step boundaries into differences of some 1e-7 m
    assert abs(s_live[i_read] - s_plain[i_read]) < (1e-6 if case != "dynamic" else 1e-9)
    assert abs(s_live[-1] - s_plain[-1]) > 0.02


def test_speed_raised_on_a_finite_path_still_stops_at_its_end(meshcat):
    """line-arc-line, v_d raised fivefold at 0.1 s: s_d rises monotonically, never
    passes the path's end and comes to rest exactly there (the smooth stop, warped)."""
    scenario = variant("line-arc-line", plant=KinematicPlantConfig(),
                       gains={"Kk": [5.0, 5.0, 5.0]})
    built, simulator, context = start(scenario, meshcat, log_rate=100.0)
    built.tuning.advance_to(simulator, 0.1)
    meshcat.SetSliderValue("v_d", 0.5)
    built.tuning.advance_to(simulator, 2.6)
    t, s_d = s_desired(built, context)
    length = built.path.length
    assert np.all(np.diff(s_d) >= -1e-12)
    rate = np.diff(s_d) / np.diff(t)
    assert 0.49 < rate.max() <= 0.5 + 1e-9  # the new speed, never more
    assert s_d.max() <= length + 1e-12
    np.testing.assert_allclose(s_d[t >= 2.5], length, rtol=0, atol=1e-12)
    # without the change s_d would still be far from the end
    assert built.s0 + 0.1 * 2.6 < length - 0.5


@pytest.mark.parametrize("name", ["paper", "paper-ideal"])
def test_paper_logs_unchanged_when_tuning_is_off(name):
    """Without tuning the paper's loop is the TrajectorySource of the desired profile
    into the planner, bit for bit as a loop assembled here from the package's systems."""
    scenario = load_scenario(name)
    duration = 0.3
    run = simulate(scenario, duration=duration)
    built = _build(scenario)
    assert built.controller.GetSubsystemByName("desired").get_name() == "desired"
    assert built.controller.planner.HasInputPort("desired")
    assert built.controller.planner.num_continuous_states() == 0
    assert "v_d" not in built.controller.planner.parameter_index

    model, nominal = _models(scenario)
    path = make_path(scenario.path)
    q0 = np.asarray(scenario.q0, dtype=float)
    s0 = path.project(model.ee_position(q0))
    g, d = scenario.gains, scenario.desired
    builder = DiagramBuilder()
    plant = builder.AddSystem(MobileManipulatorPlant(model, q0=q0, z0=scenario.z0))
    source = builder.AddSystem(BishopPathSource(
        path, s0=s0, projection_gain=scenario.controller.projection_gain))
    profile = builder.AddSystem(TrajectorySource(desired_profile(
        s0, speed=d.speed, length=path.length, d2=d.d2, d3=d.d3, stop_time=d.stop_time),
        output_derivative_order=2))
    planner = builder.AddSystem(KinematicPlanner(nominal, Kk=g.Kk,
                                                 projection_gain=source.projection_gain))
    smc = builder.AddSystem(SlidingModeController(nominal, Kd=g.Kd, K=g.K, Lambda=g.Lambda))
    builder.Connect(profile.get_output_port(), planner.GetInputPort("desired"))
    builder.Connect(source.GetOutputPort("path_state"), planner.GetInputPort("path_state"))
    for name in ("ee_position", "ee_velocity"):
        builder.Connect(plant.GetOutputPort(name), source.GetInputPort(name))
    builder.Connect(plant.GetOutputPort("state"), planner.GetInputPort("state"))
    builder.Connect(plant.GetOutputPort("state"), smc.GetInputPort("state"))
    for name in ("z_ref", "z_ref_dot"):
        builder.Connect(planner.GetOutputPort(name), smc.GetInputPort(name))
    builder.Connect(smc.GetOutputPort("control"), plant.GetInputPort("control"))
    sinks = {}
    for name, port in (("state", plant.GetOutputPort("state")),
                       ("e_xi", planner.GetOutputPort("e_xi")),
                       ("z_ref", planner.GetOutputPort("z_ref")),
                       ("sigma", smc.GetOutputPort("sigma")),
                       ("tau", smc.GetOutputPort("control"))):
        sinks[name] = builder.AddSystem(VectorLogSink(port.size(), 1.0 / 200.0))
        builder.Connect(port, sinks[name].get_input_port())
    simulator = Simulator(builder.Build())
    configure_integrator(simulator, scenario)
    simulator.AdvanceTo(duration)
    context = simulator.get_context()

    def log(name):
        return sinks[name].FindLog(context).data().T

    np.testing.assert_array_equal(run.q, log("state")[:, :8])
    np.testing.assert_array_equal(run.z, log("state")[:, 8:])
    for name in ("e_xi", "z_ref", "sigma", "tau"):
        np.testing.assert_array_equal(getattr(run, name), log(name), name)


def test_live_profile_parameters_reject_bad_values():
    scenario = load_scenario("paper")
    model, _ = _models(scenario)
    planner = KinematicPlanner(model, profile=desired_profile(0.0, speed=0.2, d2=0.01))
    context = planner.CreateDefaultContext()
    assert (planner.get_gain(context, "v_d"), planner.get_gain(context, "d2_d"),
            planner.get_gain(context, "d3_d")) == (0.2, 0.01, 0.0)
    for name, value, message in (("v_d", -0.1, "v_d must be >= 0"),
                                 ("d2_d", np.nan, "d2_d must be one finite number"),
                                 ("d3_d", [0.1, 0.2], "d3_d must be one finite number")):
        with pytest.raises(ValueError, match=message):
            planner.set_gain(context, name, value)
    assert planner.get_gain(context, "v_d") == 0.2
    with pytest.raises(ValueError, match="has no gain 'v_d'"):  # fed by a TrajectorySource
        KinematicPlanner(model).set_gain(context, "v_d", 0.1)
    resting = PiecewisePolynomial(np.zeros((3, 1)))  # s_d' = 0 at the start: no v_d0
    with pytest.raises(ValueError, match="give the planner its speed"):
        KinematicPlanner(model, profile=resting)
    with pytest.raises(ValueError, match="desired speed must be positive"):
        KinematicPlanner(model, profile=desired_profile(0.0), speed=0.0)
    slow = KinematicPlanner(model, profile=resting, speed=0.05)
    assert slow.get_gain(slow.CreateDefaultContext(), "v_d") == 0.05
    with pytest.raises(ValueError, match="needs the desired profile as a 3-vector"):
        KinematicPlanner(model, profile=PiecewisePolynomial(np.zeros((2, 1))))
