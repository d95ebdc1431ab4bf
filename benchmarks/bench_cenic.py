"""Drake's CENIC integrator for the contact plant, measured against SAP: why the contact
plant stays discrete.

CENIC (``SimulatorConfig(integration_scheme="cenic")``, ``pydrake.multibody.cenic``)
integrates a *continuous* MultibodyPlant with contact. This script runs ``paper-contact``
on a continuous copy of the contact plant under CENIC in several setups and, back to
back, on the package's SAP plant (1 ms), and records each setup's wall time over SAP's
and the largest end-effector distance from the SAP run after 1 s.  It needs three
changes that the package does not make, applied here in-process only:

- ``plant_config.time_step: 0`` (CENIC refuses a discrete plant; the package's
  ``ContactPlantConfig`` requires a step), with ``s`` continuous;
- a tiny mass on the file's massless bodies (CENIC refuses "Composite for body 'turret'
  has zero mass"; SAP accepts it);
- for the PD-controlled actuators (``implicit_feedback``) the desired velocity negated:
  CENIC applies ``-Kd vd`` where SAP applies ``+Kd vd`` (:func:`pd_sign`).

    .venv/bin/python benchmarks/bench_cenic.py [--repeat 3] [--json FILE]

On Drake 1.51 it stops before the first step: CENIC there needs the MultibodyPlant as a
direct child of the root diagram, which the package's ``MultibodyRobot`` diagram is not.
"""

import argparse
import copy
import dataclasses
import importlib.metadata
import json
import platform
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

import pathfollow_drake.plants.contact.robot as contact_robot
from pathfollow_drake import load_scenario, simulate
from pathfollow_drake.plants import ContactPlantConfig

ROOT = Path(__file__).resolve().parents[1]
TINY_MASS = 1e-6  # kg on each massless body of the continuous plant


@dataclasses.dataclass
class _ContinuousContactPlant(ContactPlantConfig):
    """The contact plant with ``plant_config.time_step == 0`` allowed, ``s`` continuous."""

    def check(self, scenario=None, model=None):
        step, self.plant_config.time_step = self.plant_config.time_step, 1e-3
        try:
            super().check(None, None)
        finally:
            self.plant_config.time_step = step

    def controller_options(self, scenario):
        return {"kinematic": False, "path_sample_period": None}


_NEGATE_VD = [False]
_set_state, _gains = contact_robot.MultibodyRobot.set_state, contact_robot._desired_state_gains


def _set_state_with_mass(self, context, q, z=None):
    from pydrake.multibody.tree import BodyIndex

    _set_state(self, context, q, z)
    if self.plant.time_step() == 0:
        plant_context = self.GetMutableSubsystemContext(self.plant, context)
        for i in range(1, self.plant.num_bodies()):
            body = self.plant.get_body(BodyIndex(i))
            if body.get_mass(plant_context) == 0.0:
                body.SetMass(plant_context, TINY_MASS)


def _desired_state_gains(plant, A):
    out = _gains(plant, A)
    return {k: -v for k, v in out.items()} if _NEGATE_VD[0] and plant.time_step() == 0 else out


contact_robot.MultibodyRobot.set_state = _set_state_with_mass
contact_robot._desired_state_gains = _desired_state_gains


def cenic(*, implicit_feedback, sample_rate=None, hold=None, accuracy=1e-3, fixed_step=None):
    base = load_scenario("paper-contact")
    fields = {f.name: getattr(base.plant, f.name) for f in dataclasses.fields(base.plant)}
    fields["plant_config"] = copy.deepcopy(base.plant.plant_config)
    fields["plant_config"].time_step = 0.0
    fields["implicit_feedback"] = implicit_feedback
    controller = dataclasses.replace(base.controller, **{
        k: v for k, v in (("sample_rate", sample_rate), ("hold", hold)) if v is not None})
    simulator = SimulatorConfig(integration_scheme="cenic", accuracy=accuracy,
                                max_step_size=fixed_step or 1e-2,
                                use_error_control=fixed_step is None)
    return dataclasses.replace(base, plant=_ContinuousContactPlant(**fields),
                               controller=controller, simulator=simulator)


#: name -> (negate the PD desired velocity, scenario)
SETUPS = {
    "law at every step (as paper-contact), whole law as input, fixed 1 ms":
        (False, lambda: cenic(implicit_feedback=False, fixed_step=1e-3)),
    "law at every step, PD actuators (vd negated), fixed 1 ms":
        (True, lambda: cenic(implicit_feedback=True, fixed_step=1e-3)),
    "law held at 1 kHz (hold: true), whole law as input, fixed 1 ms":
        (False, lambda: cenic(implicit_feedback=False, hold=True, fixed_step=1e-3)),
    "law held at 1 kHz, whole law as input, accuracy 1e-3":
        (False, lambda: cenic(implicit_feedback=False, hold=True)),
    "continuous law, PD actuators (vd negated), accuracy 1e-3":
        (True, lambda: cenic(implicit_feedback=True, sample_rate=0.0)),
    "continuous law, whole law as input, accuracy 1e-3":
        (False, lambda: cenic(implicit_feedback=False, sample_rate=0.0)),
}


def pd_sign() -> dict:
    """One joint, a PD actuator with ``Kd = 1``, desired velocity +1: the velocity after
    2 s under SAP (1 ms) and under CENIC on the same continuous plant."""
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.multibody.tree import PdControllerGains, RevoluteJoint, SpatialInertia
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    out = {}
    for step, scheme in ((1e-3, "sap"), (0.0, "cenic")):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlantSceneGraph(builder, step)
        body = plant.AddRigidBody("b", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
        joint = plant.AddJoint(RevoluteJoint("j", plant.world_frame(), body.body_frame(),
                                             [0, 0, 1]))
        plant.AddJointActuator("a", joint).set_controller_gains(PdControllerGains(p=0, d=1))
        plant.Finalize()
        source = builder.AddSystem(ConstantVectorSource([0.0, 1.0]))
        builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(
            plant.GetModelInstanceByName("DefaultModelInstance")))
        diagram = builder.Build()
        simulator = Simulator(diagram)
        if step == 0:
            ApplySimulatorConfig(SimulatorConfig(integration_scheme="cenic",
                                                 max_step_size=1e-3), simulator)
        simulator.AdvanceTo(2.0)
        out[scheme] = float(plant.GetVelocities(plant.GetMyContextFromRoot(
            simulator.get_context()))[0])
    return out


def _distance_after(run, reference, t0=1.0) -> float:
    t = reference.t[(reference.t >= t0 - 1e-9) & (reference.t <= run.t[-1] + 1e-12)]
    gap = [np.interp(t, run.t, run.p[:, k]) - np.interp(t, reference.t, reference.p[:, k])
           for k in range(3)]
    return float(np.max(np.linalg.norm(gap, axis=0)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=str(ROOT / "benchmarks" / "bench_cenic.json"))
    args = parser.parse_args()
    sap = load_scenario("paper-contact")
    walls, runs = {"sap": []}, {}
    for _ in range(args.repeat):  # alternating, best of each
        runs["sap"] = simulate(sap, duration=args.duration)
        walls["sap"].append(runs["sap"].summary["wall_time_s"])
        for name, (negate, make) in SETUPS.items():
            _NEGATE_VD[0] = negate
            runs[name] = simulate(make(), duration=args.duration)
            walls.setdefault(name, []).append(runs[name].summary["wall_time_s"])
    record = {
        "machine": {"python": platform.python_version(),
                    "drake": importlib.metadata.version("drake"), "cores": 2},
        "command": f"benchmarks/bench_cenic.py --duration {args.duration:g} "
                   f"--repeat {args.repeat}",
        "duration_s": args.duration, "sap_wall_s": min(walls["sap"]),
        "pd_sign_velocity_after_2s": pd_sign(),
        "setups": {name: {"wall_s": min(walls[name]),
                          "over_sap": min(walls[name]) / min(walls["sap"]),
                          "distance_after_1s_m": _distance_after(runs[name], runs["sap"])}
                   for name in SETUPS},
    }
    Path(args.json).write_text(json.dumps(record, indent=2) + "\n")
    for name, row in record["setups"].items():
        print(f"{row['over_sap']:5.2f}x SAP, {row['distance_after_1s_m'] * 1e3:6.3f} mm  {name}")
    print(f"PD sign (velocity after 2 s, desired +1): {record['pd_sign_velocity_after_2s']}")
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
