"""Gains sized for the robot: ``gains: {auto: true}`` (optionally ``bandwidth``, rad/s).

From the model's ``Q*(q0)`` (Eq. 7), the plant kind and its step, each joint's velocity
loop gets the damping gain ``Kd_i = w_i Q*_ii(q0)``: on the sliding surface the velocity
error of joint ``i`` then decays at about ``w_i`` (``Q* e_z' = -Kd e_z``, Eq. 34 with
Property 1), where ``w_i`` is the requested bandwidth ``w`` (default
:data:`DEFAULT_BANDWIDTH`) within the bound of the step:

- dynamic plant with an explicit fixed-step scheme (``simulator``): the stiffest mode
  ``lambda_max(Q*^-1 Kd)`` times the step ``h`` stays within :data:`INTEGRATOR_MARGIN`
  of the scheme's stability bound ``b`` (``monitor.EXPLICIT_STABILITY``): if
  ``lambda_max h > INTEGRATOR_MARGIN b``, every ``Kd_i`` is scaled down by the same
  factor;
- contact plant with the velocity feedback implicit in the actuators
  (``implicit_feedback``, where it applies): no bound of the step;
- contact plant with the explicit loop: the law acts on the discrete plant at its step
  ``h`` (the longer of
  the step and the sample period for a held law), and the loop of a slipping wheel
  feels only the wheel's spin inertia ``I_wheel``, so
  ``Kd_wheel <= WHEEL_MARGIN a_max I_wheel / h`` with ``a_max`` = 2 (law at every step)
  or 1 (held, one step late) (``multibody_plant.check_wheel_loop``); each arm joint
  ``Kd_i <= INTEGRATOR_MARGIN a_max Q*_ii / h`` likewise;
- kinematic plant: ``Kk h <= INTEGRATOR_MARGIN b``.

The kinematic level and the sliding surface are slower than the joint loops:
``Kk = Lambda = w / 6`` (Eq. 28, 35).  The switching gain is a stated default, ``K =
Kd / 20``: the switching term bounds a model error as large as the damping term's at a
velocity error of 0.05 (m/s or rad/s).  A gain given in the scenario (a field of
``gains`` other than its default) overrides the computed one.  :func:`gains_line` is the
result as one line of YAML to paste into a scenario.
"""

import dataclasses
import math

import numpy as np

__all__ = [
    "DEFAULT_BANDWIDTH",
    "INTEGRATOR_MARGIN",
    "WHEEL_MARGIN",
    "auto_gains",
    "gains_line",
    "resolve_gains",
]

#: The joint loops' bandwidth without ``gains.bandwidth``, rad/s.
DEFAULT_BANDWIDTH = 30.0
#: The fraction of an explicit scheme's (or a discrete loop's) stability bound used.
INTEGRATOR_MARGIN = 0.5
#: The fraction of the contact plant's wheel-loop bound used (``Kd h / I_wheel``).
WHEEL_MARGIN = 0.75
#: ``Kk = Lambda = bandwidth / SLOWER``; ``K = Kd / SWITCHING``.
SLOWER = 6.0
SWITCHING = 20.0


def _defaults():
    from ..scenario import GainsConfig

    return GainsConfig()


def _given(gains) -> dict:
    """The gain fields of ``gains`` that differ from their defaults (given by hand)."""
    default = _defaults()
    return {name: getattr(gains, name) for name in ("Kk", "Kd", "K", "Lambda")
            if np.shape(getattr(gains, name)) != np.shape(getattr(default, name))
            or not np.array_equal(getattr(gains, name), getattr(default, name))}


def auto_gains(scenario, model):
    """The scenario's gains with ``Kk``, ``Kd``, ``K`` and ``Lambda`` computed for
    ``model`` (:class:`~pathfollow_drake.robot.MobileManipulatorModel`) at the scenario's
    ``q0``, plant kind and step (module docstring), those given by hand kept; a
    :class:`~pathfollow_drake.scenario.GainsConfig` with ``auto`` false."""
    from ..plants import ContactPlantConfig, KinematicPlantConfig
    from ..plants.contact import WHEEL_LOOP_BOUND, wheel_spin_inertia
    from .monitor import EXPLICIT_STABILITY

    gains = scenario.gains
    bandwidth = float(gains.bandwidth) if gains.bandwidth else DEFAULT_BANDWIDTH
    if not (math.isfinite(bandwidth) and bandwidth > 0):
        raise ValueError(f"gains.bandwidth must be positive, got {gains.bandwidth}")
    Q = np.asarray(model.Q_star(np.asarray(scenario.q0, dtype=float)))
    inertia = np.diag(Q).copy()
    Kd = bandwidth * inertia
    Kk = bandwidth / SLOWER
    plant, simulator = scenario.plant, scenario.simulator
    if isinstance(plant, ContactPlantConfig):
        rate = scenario.controller.sample_rate
        held = rate > 0 and scenario.controller.hold
        h = max(plant.time_step, 1.0 / rate) if held else plant.time_step
        a_max = WHEEL_LOOP_BOUND["sampled" if held else "continuous"]
        if plant.explicit_reason(scenario, model, Kd=np.diag(Kd)) is not None:
            # the explicit loop: the step bounds it (an implicit one has no such bound)
            Kd[:2] = np.minimum(Kd[:2], WHEEL_MARGIN * a_max * wheel_spin_inertia(model) / h)
            Kd[2:] = np.minimum(Kd[2:], INTEGRATOR_MARGIN * a_max * inertia[2:] / h)
    else:
        bound = EXPLICIT_STABILITY.get(simulator.integration_scheme)
        explicit = bound is not None and not simulator.use_error_control
        h = simulator.max_step_size
        if explicit and isinstance(plant, KinematicPlantConfig):
            Kk = min(Kk, INTEGRATOR_MARGIN * bound / h)
        elif explicit:
            stiffest = float(np.max(np.linalg.eigvals(np.linalg.solve(Q, np.diag(Kd))).real))
            limit = INTEGRATOR_MARGIN * bound / h
            if stiffest > limit:
                Kd *= limit / stiffest
    computed = {"Kk": [Kk] * 3, "Kd": Kd.tolist(), "K": (Kd / SWITCHING).tolist(),
                "Lambda": [bandwidth / SLOWER] * model.nz}
    computed.update(_given(gains))
    return dataclasses.replace(gains, auto=False, bandwidth=0.0,
                               **{k: _plain(v) for k, v in computed.items()})


def _plain(value):
    """A gain as YAML writes it: a float or a list of floats (6 significant digits)."""
    if np.ndim(value) == 0:
        return float(f"{float(value):.6g}")
    return [_plain(v) for v in value]


def resolve_gains(scenario, model):
    """The scenario itself, or with ``gains: {auto: true}`` a copy with the computed gains
    (:func:`auto_gains`)."""
    if not getattr(scenario.gains, "auto", False):
        return scenario
    return dataclasses.replace(scenario, gains=auto_gains(scenario, model))


def gains_line(gains) -> str:
    """``gains: {Kk: [...], Kd: [...], K: [...], Lambda: [...]}``: one line of YAML to
    paste into a scenario (6 significant digits)."""
    def text(value):
        if np.ndim(value) == 0:
            return f"{float(value):.6g}"
        return "[" + ", ".join(text(v) for v in value) + "]"

    return ("gains: {" + ", ".join(f"{name}: {text(getattr(gains, name))}"
                                   for name in ("Kk", "Kd", "K", "Lambda")) + "}")
