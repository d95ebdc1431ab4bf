"""``.. benchmark-records::``: the performance tables from the benchmark records in
``benchmarks/*.json`` (written by ``make bench`` and ``benchmarks/bench_contact.py``), so
the site shows the numbers of the record, not a copy of them."""

import json
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2] / "benchmarks"

_LABELS = {"continuous": "continuous-time law (`paper`)",
           "sampled_1kHz": "law sampled at 1 kHz", "spline": "continuous law, spline path"}


def _norm(v):
    return sum(x * x for x in v) ** 0.5


def simulation_lines(record) -> list[str]:
    lines = [".. list-table:: ``benchmarks/bench_simulation.json``", "   :header-rows: 1", "",
             "   * - configuration", "     - integrator", "     - wall time (best of "
             f"{len(record['continuous']['wall_time_all_runs_s'])})",
             "     - x real time", "     - derivative evaluations",
             "     - final \\|e_xi\\| vs tight run", "     - largest difference, last 10 s",
             "     - wall / floor"]
    for key, label in _LABELS.items():
        row = record[key]
        lines += [f"   * - {label.replace('`', '``')}",
                  f"     - {row['integrator']}, fixed {row['fixed_step_s'] * 1e3:g} ms",
                  f"     - {row['wall_time_s']:.1f} s",
                  f"     - {row['realtime_factor']:.2f}",
                  f"     - {row['derivative_evaluations']}",
                  f"     - {row['final_e_xi_difference']:.1e} m",
                  f"     - {row['max_e_xi_difference_last_10s']:.1e} m",
                  f"     - {row['wall_over_floor']:.2f}x ({row['floor_s']:.2f} s)"]
    lines += ["", f"Simulated time {record['duration_s']:g} s; the tight run: "
              f"{record['tight_run']}; spline wall time / line wall time: "
              f"{record['spline_over_line']:.2f}; machine: "
              f"{record['machine']['cores']} cores, Python {record['machine']['python']}.", ""]
    sweep = record.get("sweep_throughput")
    if sweep:
        lines += [f"``simulate_many``: {sweep['runs']} runs of {sweep['duration_s']:g} s took "
                  f"{sweep['serial_wall_s']:.1f} s one after the other and "
                  f"{sweep['parallel_wall_s']:.1f} s on {sweep['processes']} worker "
                  f"processes ({sweep['speedup']:.2f}x).", ""]
    return lines


def _bench_contact():
    """``benchmarks/bench_contact.py`` as a module: its table is the README's too."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_contact", ROOT / "bench_contact.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def contact_lines(record) -> list[str]:
    module = _bench_contact()
    rows = module.table_rows(record)
    lines = [".. list-table:: ``benchmarks/bench_contact.json``", "   :header-rows: 1", ""]
    for row in rows:
        lines.append(f"   * - {row[0]}")
        lines += [f"     - {cell}" for cell in row[1:]]
    lines += ["", f"Best of {record['repeat']} alternating runs each, timed around "
              f"``simulate``; machine: {record['machine']['cores']} cores, Python "
              f"{record['machine']['python']}.  Targets:", ""]
    lines += [f"- {line}" for line in module.target_lines(record)]
    return lines + ["", module.step_line(record), ""]


class BenchmarkRecords(SphinxDirective):
    required_arguments = 1  # simulation | contact

    def run(self):
        kind = self.arguments[0]
        name = {"simulation": "bench_simulation.json", "contact": "bench_contact.json"}[kind]
        path = ROOT / name
        self.env.note_dependency(str(path))
        record = json.loads(path.read_text())
        lines = simulation_lines(record) if kind == "simulation" else contact_lines(record)
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(StringList(lines, source=name), 0, node)
        return node.children


def setup(app):
    app.add_directive("benchmark-records", BenchmarkRecords)
    return {"parallel_read_safe": True, "version": "1"}
