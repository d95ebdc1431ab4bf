"""Robustness studies: many closed-loop runs over model errors, disturbances, initial
poses and gains, on Dask distributed, streamed to a Parquet table.

A study is a base scenario, named variations (random with a seed, or a grid) and a
count, declared in YAML (named studies live in ``studies.yaml``, :mod:`.definition`)::

    name: my-study
    scenario: paper            # a named scenario or a scenario YAML file
    count: 50
    seed: 1
    duration: 5.0              # 0 = the scenario's
    variations:
      - {name: link3_mass, parameter: mass_scale, body: link3, range: [0.5, 1.5]}
      - {name: gravity_dropped, parameter: drop_gravity, values: [0, 1]}
      - {name: K, parameter: gain, gain: K, values: [5, 10, 20]}

Each item is a :class:`~pathfollow_drake.scenario.Scenario` whose id is a hash of the
item fully resolved (its scenario's content, the robot file's content, the package's
version, the log rate and the convergence criterion): :func:`run_study` runs the ids that
are not in the folder's table yet (and, by default, those whose row is an error), so an
edit of the base scenario or of the robot file means new rows, never stale ones.

- :mod:`.definition`: :class:`Study`, :class:`Variation`, :func:`load_study`;
- :mod:`.items`: :func:`study_items` and :func:`run_item`;
- :mod:`.table`: the folder, :func:`read_table` and :func:`summarize`;
- :mod:`.study`: :func:`run_study`;
- :mod:`.cluster`: Dask clients and :func:`simulate_many`;
- :mod:`.figures`: :func:`plot_study`.
"""

from .cluster import simulate_many
from .definition import PARAMETERS, ConvergenceConfig, Study, Variation, list_studies, load_study
from .figures import plot_study
from .items import StudyItem, run_item, study_items
from .study import run_study
from .table import DEFINITION, FIGURE, SUMMARY, TABLE, read_table, summarize

__all__ = [
    "ConvergenceConfig",
    "DEFINITION",
    "FIGURE",
    "PARAMETERS",
    "SUMMARY",
    "Study",
    "StudyItem",
    "TABLE",
    "Variation",
    "list_studies",
    "load_study",
    "plot_study",
    "read_table",
    "run_item",
    "run_study",
    "simulate_many",
    "study_items",
    "summarize",
]
