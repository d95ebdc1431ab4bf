"""Floor of the Drake-Python cost: four trivial Python LeafSystems wired like the closed
loop (plant 13 states, path source 1, planner, controller 5; same port fan-out), zero
numerics, fixed-step RK3 at 1 ms.  Prints the wall time per derivative evaluation; the
paper scenario needs about 60 000 of them for its 20 s.

Run: .venv/bin/python benchmarks/bench_framework_overhead.py
"""

import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem


class Trivial(LeafSystem):
    def __init__(self, n_in, n_out, n_x):
        LeafSystem.__init__(self)
        self.ins = [self.DeclareVectorInputPort(f"u{i}", 5) for i in range(n_in)]
        self.n_x = n_x
        if n_x:
            self.DeclareContinuousState(n_x)
        deps = {self.xc_ticket()} if n_x else {self.all_sources_ticket()}
        for i in range(n_out):
            self.DeclareVectorOutputPort(f"y{i}", 5, self._calc, deps)

    def _calc(self, context, output):
        if not self.n_x:  # feedthrough systems read their inputs
            for port in self.ins:
                port.Eval(context)
        output.SetFromVector(np.zeros(5))

    def DoCalcTimeDerivatives(self, context, derivatives):
        for port in self.ins:
            port.Eval(context)
        derivatives.get_mutable_vector().SetFromVector(np.zeros(self.n_x))


def main(duration=2.0):
    b = DiagramBuilder()
    plant, source = b.AddSystem(Trivial(1, 3, 13)), b.AddSystem(Trivial(2, 4, 1))
    planner, controller = b.AddSystem(Trivial(6, 4, 0)), b.AddSystem(Trivial(3, 2, 5))
    b.Connect(plant.get_output_port(0), source.get_input_port(0))
    b.Connect(plant.get_output_port(1), source.get_input_port(1))
    for i in range(4):
        b.Connect(source.get_output_port(i), planner.get_input_port(i))
    for i in (4, 5):
        b.Connect(plant.get_output_port(2), planner.get_input_port(i))
    b.Connect(plant.get_output_port(2), controller.get_input_port(0))
    b.Connect(planner.get_output_port(0), controller.get_input_port(1))
    b.Connect(planner.get_output_port(1), controller.get_input_port(2))
    b.Connect(controller.get_output_port(0), plant.get_input_port(0))
    simulator = Simulator(b.Build())
    integrator = simulator.get_mutable_integrator()
    integrator.set_fixed_step_mode(True)
    integrator.set_maximum_step_size(1e-3)
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    per_eval = wall / integrator.get_num_derivative_evaluations()
    print(f"{per_eval * 1e6:.1f} us per derivative evaluation; "
          f"60 000 evaluations (paper, 20 s) = {60_000 * per_eval:.1f} s of framework alone")


if __name__ == "__main__":
    main()
