"""``.. public-api::``: the reference of every name in ``pathfollow_drake.__all__``, by
topic.  The topics only order the page: a public name that no topic lists still gets
its entry (under "More"), and a listed name that is no longer public is left out, so
the page always covers exactly the package's public names."""

import inspect

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

TOPICS = [
    ("Run a scenario", ["Scenario", "load_scenario", "list_scenarios", "simulate",
                        "simulate_many", "Result", "build_diagram", "configure_integrator",
                        "SimulationStopped", "ScenarioDeprecationWarning"]),
    ("The systems", ["PathFollowingController", "BishopPathSource", "KinematicPlanner",
                     "SlidingModeController", "desired_profile", "MobileManipulatorPlant",
                     "KinematicPlant", "MultibodyRobot", "add_multibody_robot",
                     "MeshcatTuning", "add_tuning"]),
    ("Paths", ["Path", "BishopFrame", "StraightLine", "CircularArc", "Helix", "SplinePath",
               "ParametricCurve", "CompositePath", "Chain"]),
    ("The robot", ["MobileManipulatorModel", "RobotConfig", "BodyOverride",
                   "ModelFileWarning", "default_model_file"]),
    ("Limits", ["LimitsConfig", "JointLimitOverride", "JointLimits"]),
    ("Orientation", ["OrientationConfig", "OrientationTask", "FullOrientation",
                     "AxisOrientation"]),
    ("Plants", ["ContactConfig", "ContactPlantConfig", "DynamicPlantConfig",
                "KinematicPlantConfig"]),
    ("Studies", ["Study", "Variation", "load_study", "run_study"]),
]


def api_lines(package) -> list[str]:
    public = list(package.__all__)
    lines, done = [], set()
    topics = TOPICS + [("More", [n for n in public if not any(n in t[1] for t in TOPICS)])]
    for title, names in topics:
        names = [n for n in names if n in public]
        if not names:
            continue
        lines += [title, "-" * len(title), ""]
        for name in names:
            obj = getattr(package, name)
            if inspect.isclass(obj):
                lines += [f".. autoclass:: {package.__name__}.{name}", "   :members:", ""]
            else:
                lines += [f".. autofunction:: {package.__name__}.{name}", ""]
            done.add(name)
    return lines


class PublicApi(SphinxDirective):
    required_arguments = 1

    def run(self):
        package = __import__(self.arguments[0], fromlist=["__all__"])
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(StringList(api_lines(package), source="public-api"), 0,
                                node, match_titles=True)
        return node.children


def setup(app):
    app.add_directive("public-api", PublicApi)
    return {"parallel_read_safe": True, "version": "1"}
