"""Floors under any pure-Python implementation of the closed loop, for 20 s simulated.

- Framework floor (`floor`): four trivial Python LeafSystems wired like the closed loop
  (plant 13 states with its state as a C++ state port, path source 1 state and 4 outputs,
  planner 6 inputs, controller 5 states or a 1 kHz discrete update), zero numerics,
  fixed-step RK3 or RK2 at 1 ms as in the benchmark.
- Model floor (`model_floor`): the MultibodyPlant calls alone that the loop makes per
  derivative evaluation, with the SPEC's models (the true robot for the plant, the
  nominal one for the controller, kinematics shared), at a new configuration each time
  so that no Drake cache is reused.  Per evaluation of the continuous law: the plant's
  positions and velocities, its mass matrix, one inverse dynamics and gravity; the
  end-effector pose and spatial Jacobian (p, p' = J* z, and J*, J*' for Eq. 27); the
  nominal model's positions, mass matrix, and two velocity settings and inverse dynamics
  for Chat* z_dyn (polarization).  The sampled law makes the plant's share twice per
  sample (one RK2 step per sample) and the controller's once.

Run: .venv/bin/python benchmarks/bench_framework_overhead.py
"""

import time

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import ContinuousStateIndex, DiagramBuilder, LeafSystem

from pathfollow_drake import load_scenario
from pathfollow_drake.run.simulation import _models


class Trivial(LeafSystem):
    def __init__(self, in_sizes, n_out, n_x, state_output=False, sample_period=None):
        LeafSystem.__init__(self)
        self.ins = [self.DeclareVectorInputPort(f"u{i}", n) for i, n in enumerate(in_sizes)]
        self.n_x = 0
        if sample_period:  # the sampled controller: held output = a discrete state group
            held = self.DeclareDiscreteState(5)
            self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._update)
            self.DeclareStateOutputPort("y0", held)
            return
        self.n_x = n_x
        if n_x:
            self.DeclareContinuousState(n_x)
        first = 0
        if state_output:
            self.DeclareStateOutputPort("y0", ContinuousStateIndex(0))
            first = 1
        deps = {self.xc_ticket()} if n_x else {self.all_sources_ticket()}
        for i in range(first, n_out):
            self.DeclareVectorOutputPort(f"y{i}", 5, self._calc, deps)

    def _read_inputs(self, context):
        for port in self.ins:
            port.Eval(context)

    def _update(self, context, discrete_state):
        self._read_inputs(context)
        discrete_state.get_mutable_vector(0).SetFromVector(np.zeros(5))

    def _calc(self, context, output):
        if not self.n_x:  # feedthrough systems read their inputs
            self._read_inputs(context)
        output.SetFromVector(np.zeros(5))

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.n_x:
            self._read_inputs(context)
            derivatives.get_mutable_vector().SetFromVector(np.zeros(self.n_x))


def floor(sample_period, integrator="runge_kutta2", duration=2.0):
    b = DiagramBuilder()
    plant = b.AddSystem(Trivial([5], 3, 13, state_output=True))
    source = b.AddSystem(Trivial([5, 5], 4, 1))
    planner = b.AddSystem(Trivial([5, 5, 5, 5, 13, 5], 4, 0))
    controller = b.AddSystem(Trivial([13, 5, 5], 2, 5, sample_period=sample_period))
    b.Connect(plant.get_output_port(1), source.get_input_port(0))
    b.Connect(plant.get_output_port(2), source.get_input_port(1))
    for i in range(4):
        b.Connect(source.get_output_port(i), planner.get_input_port(i))
    b.Connect(plant.get_output_port(0), planner.get_input_port(4))
    b.Connect(plant.get_output_port(1), planner.get_input_port(5))
    b.Connect(plant.get_output_port(0), controller.get_input_port(0))
    b.Connect(planner.get_output_port(0), controller.get_input_port(1))
    b.Connect(planner.get_output_port(1), controller.get_input_port(2))
    b.Connect(controller.get_output_port(0), plant.get_input_port(0))
    simulator = Simulator(b.Build())
    integrator = ResetIntegratorFromFlags(simulator, integrator, 1e-3)
    integrator.set_fixed_step_mode(True)
    integrator.set_maximum_step_size(1e-3)
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    return wall / integrator.get_num_derivative_evaluations(), wall * 20.0 / duration


def model_floor(n=4000, scenario="paper"):
    """Seconds of MultibodyPlant calls alone per derivative evaluation: (plant's share,
    controller's share).  20 s of the continuous law at RK2 1 ms costs at least
    40 000 x (plant + controller); the sampled law 20 000 x (2 plant + controller)."""
    model, nominal = _models(load_scenario(scenario))
    rng = np.random.default_rng(0)
    q0 = np.asarray(load_scenario(scenario).q0, dtype=float)
    qs = [model.plant_positions(q0 + 0.01 * rng.standard_normal(q0.size)) for _ in range(n)]
    vs = [0.1 * rng.standard_normal(q0.size) for _ in range(n)]
    plant, context = model.plant, model._context
    nplant, ncontext = nominal.plant, nominal._context
    forces, nforces = MultibodyForces(plant), MultibodyForces(nplant)
    frame, world, zero3 = model.ee_frame, plant.world_frame(), np.zeros(3)
    vdot = np.zeros(q0.size)

    def plant_share():
        for q, v in zip(qs, vs):
            plant.SetPositions(context, q)
            plant.SetVelocities(context, v)
            plant.CalcMassMatrix(context)
            plant.CalcInverseDynamics(context, vdot, forces)
            plant.CalcGravityGeneralizedForces(context)
            frame.CalcPoseInWorld(context)
            plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame, zero3,
                                              world, world)

    def controller_share():
        for q, v in zip(qs, vs):
            nplant.SetPositions(ncontext, q)
            nplant.CalcMassMatrix(ncontext)
            for sign in (1.0, -1.0):
                nplant.SetVelocities(ncontext, sign * v)
                nplant.CalcInverseDynamics(ncontext, vdot, nforces)

    shares = []
    for share in (plant_share, controller_share):
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            share()
            best = min(best, (time.perf_counter() - t0) / n)
        shares.append(best)
    return tuple(shares)


def main():
    for name, period, integrator in (("continuous", None, "runge_kutta2"),
                                     ("continuous", None, "runge_kutta3"),
                                     ("sampled 1 kHz", 1e-3, "runge_kutta2")):
        per_eval, per_20s = floor(period, integrator)
        print(f"{name:<14} {integrator:<13} {per_eval * 1e6:6.1f} us per derivative "
              f"evaluation; {per_20s:5.2f} s of framework alone for 20 s simulated")
    plant_s, controller_s = model_floor()
    print(f"multibody calls: plant {plant_s * 1e6:.1f} us, controller {controller_s * 1e6:.1f} us "
          f"per evaluation; for 20 s: continuous RK2 1 ms "
          f"{40000 * (plant_s + controller_s):.2f} s, sampled 1 kHz "
          f"{20000 * (2 * plant_s + controller_s):.2f} s")


if __name__ == "__main__":
    main()
