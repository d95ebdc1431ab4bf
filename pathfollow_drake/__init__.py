"""pathfollow_drake: robust Bishop-frame path following for non-holonomic mobile
manipulators, built from Drake systems.

The method is that of Dyba & Mazur, "A robust path following algorithm based on the
orthogonal Bishop parametrization for a non-holonomic mobile manipulator" (AMCS);
equation numbers in the code (Eq. N) refer to that paper.

The subpackages are the blocks of the loop's diagram, each importing only those below it
(the architecture page of the documentation draws them): ``cli`` -> ``study`` -> ``run``
-> ``scenario`` -> ``visualization``, ``plants``, ``systems`` -> ``robot``, ``paths`` ->
``common``.
"""

import importlib

from . import _moved

# where each public name lives; imported on first use (PEP 562), so that
# ``import pathfollow_drake`` is quick and a command can speak before Drake has loaded
_EXPORTS = {
    "paths": ["BishopFrame", "Chain", "CircularArc", "CompositePath", "Helix",
              "ParametricCurve", "Path", "SplinePath", "StraightLine"],
    "robot": ["BodyOverride", "MobileManipulatorModel", "RobotConfig", "default_model_file",
              "ModelFileWarning"],
    "robot.limits": ["JointLimitOverride", "JointLimits", "LimitOptions", "LimitsConfig"],
    "systems": ["BishopPathSource", "ContinuousLaw", "ControllerGains", "KinematicPlanner",
                "PathFollowingController", "ProjectionOptions", "SampledIntegralLaw",
                "SlidingModeController", "VelocityCommand", "ZeroOrderHoldLaw",
                "desired_profile", "AxisOrientation", "FullOrientation", "OrientationConfig",
                "OrientationTask"],
    "plants": ["ContactPlantConfig", "DynamicPlantConfig", "KinematicPlant",
               "KinematicPlantConfig", "MobileManipulatorPlant", "MultibodyRobot",
               "add_multibody_robot"],
    "scenario": ["ContactConfig", "Scenario", "ScenarioDeprecationWarning", "list_scenarios",
                 "load_scenario"],
    "run": ["Result", "SimulationStopped", "build_diagram", "configure_integrator",
            "simulate"],
    "study": ["Study", "Variation", "load_study", "run_study", "simulate_many"],
    "visualization": ["MeshcatTuning", "add_tuning"],
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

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
    "AxisOrientation",
    "FullOrientation",
    "OrientationConfig",
    "OrientationTask",
]


_moved.install(__name__)


def __getattr__(name):
    """A public name (imported from its module on first use) or a submodule."""
    module = _WHERE.get(name)
    if module is None:
        try:
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as err:
            if err.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
