"""The whole controller as one Drake diagram: path source, desired profile, kinematic
planner and sliding-mode controller (or a velocity command)."""

from __future__ import annotations

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from ..paths import Path
from ..robot import MobileManipulatorModel
from ..robot.limits import JointLimits
from .controller.system import (
    ContinuousLaw,
    LawMode,
    SampledIntegralLaw,
    SlidingModeController,
    ZeroOrderHoldLaw,
    law_mode,
)
from .gains import ControllerGains
from .path_source import DEFAULT_PROJECTION_GAIN, BishopPathSource
from .planner.orientation import OrientationTask
from .planner.system import KinematicPlanner, desired_profile

__all__ = ["ControllerGains", "PathFollowingController", "ProjectionOptions",
           "VelocityCommand"]


@dataclass
class ProjectionOptions:
    """The path source's options (:class:`BishopPathSource`): ``gain`` the ``gamma`` of
    the stabilised Eq. 20 (the planner is told the same), ``sample_period`` None for a
    continuous ``s``, or the period of its explicit Euler steps (for a discrete plant:
    with the contact plant's step and a :class:`SampledIntegralLaw` at the same period
    the whole loop steps together, with nothing left to integrate)."""

    gain: float = DEFAULT_PROJECTION_GAIN
    sample_period: float | None = None


@dataclass
class VelocityCommand:
    """No dynamic level: the robot is velocity controlled, ``state`` is ``q`` only and
    ``z_ref`` is the command (as for :class:`KinematicPlant`); no ``control``/``sigma``."""


_LEGACY = {"Kk", "Kd", "K", "Lambda", "boundary_layer", "sample_period", "hold", "kinematic",
           "projection_gain", "path_sample_period"}


def _from_keywords(gains, law, projection, keywords):
    """``(gains, law, projection)`` from the keyword form (``Kk=..., sample_period=...,
    hold=..., kinematic=..., projection_gain=..., path_sample_period=...``)."""
    unknown = set(keywords) - _LEGACY
    if unknown:
        raise TypeError(f"PathFollowingController got unexpected keyword argument(s) "
                        f"{', '.join(sorted(unknown))}")
    g = {k: keywords[k] for k in ("Kk", "Kd", "K", "Lambda", "boundary_layer") if k in keywords}
    if g:
        if gains is not None:
            raise ValueError("give the gains either as gains=ControllerGains(...) or as "
                             "keywords, not both")
        gains = ControllerGains(**g)
    sampling = {k: keywords[k] for k in ("sample_period", "hold", "kinematic") if k in keywords}
    if sampling:
        if law is not None:
            raise ValueError("give the law either as law=... or as sample_period, hold and "
                             "kinematic, not both")
        law = (VelocityCommand() if sampling.get("kinematic") else
               law_mode(sampling.get("sample_period"), sampling.get("hold", True)))
    source = {k: keywords[k] for k in ("projection_gain", "path_sample_period") if k in keywords}
    if source:
        if projection is not None:
            raise ValueError("give the path source's options either as "
                             "projection=ProjectionOptions(...) or as keywords, not both")
        projection = ProjectionOptions(source.get("projection_gain", DEFAULT_PROJECTION_GAIN),
                                       source.get("path_sample_period"))
    return (gains if gains is not None else ControllerGains(),
            law if law is not None else ContinuousLaw(),
            projection if projection is not None else ProjectionOptions())


class PathFollowingController(Diagram):
    """The whole controller as one diagram: path source, desired profile, kinematic
    planner and (unless the law is a :class:`VelocityCommand`) the sliding-mode
    controller.

    .. pydrake_system::

        name: PathFollowingController
        input_ports:
        - state
        - ee_position
        - ee_velocity
        output_ports:
        - control
        - z_ref
        - z_ref_dot
        - sigma
        - xi
        - e_xi
        - d1
        - singularity_margin
        - sigma_min_L
        - frame
        - progress_scale (with limits)
        - e_R (with an orientation task)
        - R_d (with an orientation task)

    Connect ``state``, ``ee_position`` and ``ee_velocity`` from any robot with the ports
    of :class:`MobileManipulatorPlant` and ``control`` back to its generalized forces.

    ``PathFollowingController(nominal, path, s0, gains=ControllerGains(...),
    law=ContinuousLaw(), desired=None, limits=None, projection=ProjectionOptions(),
    tunable_profile=False)``:

    - ``nominal`` the controller's model, ``path``, its starting arc length ``s0``
      (``path.project(p(q0))``);
    - ``gains``: :class:`ControllerGains`;
    - ``law``: the sliding-mode controller's sampling mode (:class:`ContinuousLaw`,
      :class:`ZeroOrderHoldLaw`, :class:`SampledIntegralLaw`), or
      :class:`VelocityCommand` for a velocity-controlled robot (then there is no
      ``control``/``sigma``, ``state`` is ``q`` only and ``z_ref`` is the command);
    - ``desired``: a trajectory of ``(s_d, d2_d, d3_d)`` (default :func:`desired_profile`
      from ``s0``);
    - ``limits`` (:class:`~pathfollow_drake.robot.limits.JointLimits`, optional): the planner
      respects the velocity limits and joint stops (then it evaluates the desired profile
      itself, with progress scaling), the controller's integral stops winding up at the
      effort limits (with ``anti_windup``); ``control`` stays the commanded torque;
    - ``projection``: :class:`ProjectionOptions` of the path source;
    - ``orientation`` (:class:`~pathfollow_drake.systems.planner.orientation.FullOrientation` or
      :class:`~pathfollow_drake.systems.planner.orientation.AxisOrientation`, optional): the tool's
      orientation as well (the planner's stacked task); ``e_R`` is its error angle
      (rad), ``R_d`` the desired end-effector rotation (9, row-major);
    - ``tunable_profile=True``: the planner evaluates the desired profile itself too
      (without limits as well), so its speed and offsets ``v_d``, ``d2_d``, ``d3_d`` are
      live parameters of the planner (:class:`KinematicPlanner`, ``set_gain``); otherwise,
      without limits, the profile is a ``TrajectorySource`` named ``desired``.

    The keyword form ``Kk=, Kd=, K=, Lambda=, boundary_layer=, sample_period=, hold=,
    kinematic=, projection_gain=, path_sample_period=`` gives the same parts (one form
    per part).
    """

    def __init__(self, nominal: MobileManipulatorModel, path: Path, s0: float, *,
                 gains: ControllerGains | None = None,
                 law: LawMode | VelocityCommand | None = None,
                 desired: PiecewisePolynomial | None = None,
                 limits: JointLimits | None = None,
                 projection: ProjectionOptions | None = None,
                 tunable_profile: bool = False, orientation: OrientationTask | None = None,
                 **keywords):
        Diagram.__init__(self)
        gains, law, projection = _from_keywords(gains, law, projection, keywords)
        if not isinstance(law, (ContinuousLaw, ZeroOrderHoldLaw, SampledIntegralLaw,
                                VelocityCommand)):
            raise ValueError(f"law must be a ContinuousLaw, ZeroOrderHoldLaw, "
                             f"SampledIntegralLaw or VelocityCommand, got {type(law).__name__}")
        kinematic = isinstance(law, VelocityCommand)
        builder = DiagramBuilder()
        if desired is None:
            desired = desired_profile(s0, length=path.length)
        if desired.rows() != 3 or desired.cols() != 1:
            raise ValueError("desired trajectory must be a 3-vector (s_d, d2_d, d3_d)")
        self.path = path
        self.s0 = float(s0)
        self.desired = desired
        self.limits = limits
        self.orientation = orientation
        self.gains, self.law, self.projection = gains, law, projection
        source = builder.AddNamedSystem("path_source", BishopPathSource(
            path, s0=s0, projection_gain=projection.gain,
            sample_period=projection.sample_period))
        gamma = source.projection_gain
        plans = limits is not None and limits.plans
        if plans:  # the planner scales the profile itself
            planner = builder.AddNamedSystem("planner", KinematicPlanner(
                nominal, Kk=gains.Kk, kinematic=kinematic, limits=limits, profile=desired,
                projection_gain=gamma, orientation=orientation))
        elif tunable_profile:  # the planner owns the profile, with its live speed and offsets
            planner = builder.AddNamedSystem("planner", KinematicPlanner(
                nominal, Kk=gains.Kk, kinematic=kinematic, profile=desired,
                projection_gain=gamma, orientation=orientation))
        else:
            profile = builder.AddNamedSystem(
                "desired", TrajectorySource(desired, output_derivative_order=2))
            planner = builder.AddNamedSystem(
                "planner", KinematicPlanner(nominal, Kk=gains.Kk, kinematic=kinematic,
                                            projection_gain=gamma, orientation=orientation))
            builder.Connect(profile.get_output_port(), planner.GetInputPort("desired"))
        builder.Connect(source.GetOutputPort("path_state"), planner.GetInputPort("path_state"))
        builder.ExportInput(planner.GetInputPort("state"), "state")
        builder.ExportInput(source.GetInputPort("ee_position"), "ee_position")
        builder.ExportInput(source.GetInputPort("ee_velocity"), "ee_velocity")
        self.path_source, self.planner, self.controller = source, planner, None
        if not kinematic:
            effort = None
            if limits is not None and limits.has_effort and limits.anti_windup:
                effort = limits.effort
            controller = builder.AddNamedSystem("controller", SlidingModeController(
                nominal, Kd=gains.Kd, K=gains.K, Lambda=gains.Lambda,
                boundary_layer=gains.boundary_layer, effort_limits=effort, mode=law))
            builder.ConnectInput("state", controller.GetInputPort("state"))
            builder.Connect(planner.GetOutputPort("z_ref"), controller.GetInputPort("z_ref"))
            builder.Connect(planner.GetOutputPort("z_ref_dot"),
                            controller.GetInputPort("z_ref_dot"))
            builder.ExportOutput(controller.GetOutputPort("control"), "control")
            self.controller = controller
        for name in ("z_ref", "z_ref_dot"):
            builder.ExportOutput(planner.GetOutputPort(name), name)
        if not kinematic:
            builder.ExportOutput(self.controller.GetOutputPort("sigma"), "sigma")
        builder.ExportOutput(source.GetOutputPort("xi"), "xi")
        builder.ExportOutput(planner.GetOutputPort("e_xi"), "e_xi")
        builder.ExportOutput(source.GetOutputPort("d1"), "d1")
        builder.ExportOutput(source.GetOutputPort("singularity_margin"), "singularity_margin")
        builder.ExportOutput(planner.GetOutputPort("sigma_min_L"), "sigma_min_L")
        builder.ExportOutput(source.GetOutputPort("frame"), "frame")
        if plans:
            builder.ExportOutput(planner.GetOutputPort("progress_scale"), "progress_scale")
        if orientation is not None:
            builder.ExportOutput(planner.GetOutputPort("e_R"), "e_R")
            builder.ExportOutput(planner.GetOutputPort("R_d"), "R_d")
        builder.BuildInto(self)
        self.set_name("path_following_controller")
