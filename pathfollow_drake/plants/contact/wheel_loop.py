"""The explicit wheel loop's check: while a wheel slips its torque loop feels only the
wheel's own spin inertia, not the robot reflected through perfect rolling (Eq. 7), so
sampled at the plant's step it diverges above a gain that :func:`check_wheel_loop`
refuses before a run.
"""

from __future__ import annotations

import numpy as np

from ...robot import MobileManipulatorModel
from ...systems.gains import as_gain_matrix

__all__ = ["WHEEL_LOOP_BOUND", "check_wheel_loop", "wheel_spin_inertia"]


#: Bounds of Kd_wheel h / I_wheel: the wheel loop of a slipping wheel is
#: ``I w' = -Kd w``; with the law evaluated at the plant's step (no delay) the discrete
#: loop ``w+ = (1 - a) w`` is stable for ``a < 2``, with the law sampled at that step and
#: acting one step late ``w+ = w - a w-`` is stable for ``a < 1``.
WHEEL_LOOP_BOUND = {"continuous": 2.0, "sampled": 1.0}


def wheel_spin_inertia(model: MobileManipulatorModel) -> float:
    """The smaller of the two wheels' moments of inertia about their own axles, kg m^2:
    all that a wheel's torque loop feels while the wheel slips."""
    inertias = []
    for name in model.config.wheel_joints:
        joint = model.plant.GetJointByName(name)
        M_BBo_B = joint.child_body().default_spatial_inertia()
        X_BM = joint.frame_on_child().GetFixedPoseInBodyFrame()
        axis_B = X_BM.rotation().multiply(joint.revolute_axis())
        I_BM_B = M_BBo_B.Shift(X_BM.translation()).CalcRotationalInertia()
        inertias.append(float(axis_B @ I_BM_B.CopyToFullMatrix3() @ axis_B))
    return min(inertias)


def check_wheel_loop(model: MobileManipulatorModel, Kd, time_step: float,
                     sample_period: float | None = None, explicit: str | None = None) -> float:
    """Refuse wheel damping gains that diverge on the contact plant's explicit loop at its
    step (the whole law on the actuation input; with implicit feedback the loop is
    stable for any gain, :class:`~pathfollow_drake.plants.ContactPlantConfig`).

    The loop ``I_wheel w' = -Kd_wheel w`` of a slipping wheel, stepped at ``h``, is stable
    while ``a = Kd_wheel h / I_wheel`` stays below 2 when the law is evaluated at every
    step (``sample_period`` None: the continuous-time controller, or a sampled one that
    does not hold its output), below 1 when the law is sampled, held and acts one sample
    late (``h`` is then the longer of the step and the sample period).  Returns ``a``;
    raises a one-line ``ValueError`` naming the gain, the step, a gain and a step that
    would work, and ``explicit``: why the loop is the explicit one.
    """
    kd = float(np.max(np.diag(as_gain_matrix(Kd, model.nz, "Kd"))[:2]))  # the wheels' gains
    inertia = wheel_spin_inertia(model)
    sampled = sample_period is not None and sample_period > 0
    h = max(time_step, sample_period) if sampled else time_step
    bound = WHEEL_LOOP_BOUND["sampled" if sampled else "continuous"]
    a = kd * h / inertia
    if not a < bound:
        kind = "sampled law, one step late" if sampled else "law at every step"
        raise ValueError(
            f"wheel loop unstable on the contact plant: Kd_wheel = {kd:g} at h = "
            f"{h * 1e3:g} ms gives Kd h / I_wheel = {a:.3g} (I_wheel = {inertia:.4g} kg m^2), "
            f"above {bound:g} ({kind}, explicit loop"
            f"{': ' + explicit if explicit else ''}); use Kd_wheel < "
            f"{bound * inertia / h:.3g} at this step or a step h < "
            f"{bound * inertia / kd * 1e3:.3g} ms")
    return a
