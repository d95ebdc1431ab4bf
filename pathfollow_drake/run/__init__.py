"""A scenario's run: its diagram and simulation (:mod:`.simulation`), the gains sized for
it (:mod:`.auto_gains`), the checks before it (:mod:`.reachability`) and during it
(:mod:`.monitor`), its results (:mod:`.results`), figures (:mod:`.figures`) and output
folder (:mod:`.output_folder`)."""

from .monitor import SimulationStalled, SimulationStopped
from .results import LOG_FIELDS, Result
from .simulation import build_diagram, configure_integrator, simulate

__all__ = ["LOG_FIELDS", "Result", "SimulationStalled", "SimulationStopped", "build_diagram",
           "configure_integrator", "simulate"]
