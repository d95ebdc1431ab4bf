"""pathfollow_drake: robust Bishop-frame path following for non-holonomic mobile
manipulators, built from Drake systems.

The method is that of Dyba & Mazur, "A robust path following algorithm based on the
orthogonal Bishop parametrization for a non-holonomic mobile manipulator" (AMCS);
equation numbers in the code (Eq. N) refer to that paper.
"""

from .paths import (
    BishopFrame,
    Chain,
    CircularArc,
    CompositePath,
    Helix,
    ParametricCurve,
    Path,
    SplinePath,
    StraightLine,
)
from .controller import ContinuousLaw, SampledIntegralLaw, SlidingModeController, ZeroOrderHoldLaw
from .limits import JointLimitOverride, JointLimits, LimitOptions, LimitsConfig
from .path_following import ControllerGains, ProjectionOptions, VelocityCommand
from .path_source import BishopPathSource
from .planner import KinematicPlanner, desired_profile
from .plant import KinematicPlant, MobileManipulatorPlant
from .multibody_plant import MultibodyRobot, add_multibody_robot
from .robot import BodyOverride, MobileManipulatorModel, RobotConfig, default_model_file
from .robot import ModelFileWarning
from .plants import ContactPlantConfig, DynamicPlantConfig, KinematicPlantConfig
from .scenarios import (
    ContactConfig,
    Scenario,
    ScenarioDeprecationWarning,
    list_scenarios,
    load_scenario,
)
from .monitor import SimulationStopped
from .results import Result
from .simulation import (
    PathFollowingController,
    build_diagram,
    configure_integrator,
    simulate,
    simulate_many,
)
from .study import Study, Variation, load_study, run_study
from .tuning import MeshcatTuning, add_tuning

__all__ = [
    "BishopFrame",
    "BishopPathSource",
    "KinematicPlanner",
    "PathFollowingController",
    "Result",
    "Scenario",
    "SlidingModeController",
    "build_diagram",
    "configure_integrator",
    "desired_profile",
    "list_scenarios",
    "load_scenario",
    "simulate",
    "simulate_many",
    "BodyOverride",
    "Chain",
    "CircularArc",
    "CompositePath",
    "Helix",
    "ParametricCurve",
    "Path",
    "SplinePath",
    "StraightLine",
    "KinematicPlant",
    "MobileManipulatorModel",
    "MobileManipulatorPlant",
    "ModelFileWarning",
    "RobotConfig",
    "default_model_file",
    "MeshcatTuning",
    "add_tuning",
    "JointLimitOverride",
    "JointLimits",
    "LimitsConfig",
    "ContactConfig",
    "ContactPlantConfig",
    "DynamicPlantConfig",
    "KinematicPlantConfig",
    "ScenarioDeprecationWarning",
    "SimulationStopped",
    "ContinuousLaw",
    "ControllerGains",
    "LimitOptions",
    "ProjectionOptions",
    "SampledIntegralLaw",
    "VelocityCommand",
    "ZeroOrderHoldLaw",
    "MultibodyRobot",
    "add_multibody_robot",
    "Study",
    "Variation",
    "load_study",
    "run_study",
]
