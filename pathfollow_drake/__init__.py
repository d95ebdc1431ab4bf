"""pathfollow_drake: robust Bishop-frame path following for non-holonomic mobile
manipulators, built from Drake systems.

The method is that of Dyba & Mazur, "A robust path following algorithm based on the
orthogonal Bishop parametrization for a non-holonomic mobile manipulator" (AMCS);
equation numbers in the code (Eq. N) refer to that paper.
"""

from .paths import (
    BishopFrame,
    CircularArc,
    CompositePath,
    Helix,
    ParametricCurve,
    Path,
    SplinePath,
    StraightLine,
)
from .controller import SlidingModeController
from .path_source import BishopPathSource
from .planner import KinematicPlanner, desired_profile
from .plant import KinematicPlant, MobileManipulatorPlant
from .robot import BodyOverride, MobileManipulatorModel, RobotConfig, default_model_file
from .scenarios import Scenario, list_scenarios, load_scenario
from .simulation import (
    PathFollowingController,
    Result,
    build_diagram,
    configure_integrator,
    simulate,
    simulate_many,
)
from .study import Study, Variation, load_study, run_study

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
    "RobotConfig",
    "default_model_file",
    "Study",
    "Variation",
    "load_study",
    "run_study",
]
