"""``.. benchmark-records::``: the performance tables from the benchmark records in
``benchmarks/*.json`` (written by ``make bench``, ``benchmarks/bench_contact.py`` and
``benchmarks/bench_cenic.py``), so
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
              f"{record['machine']['cores']} cores, Python {record['machine']['python']}, drake "
              f"{record['machine'].get('drake', 'not recorded')}.", ""]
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
              f"{record['machine']['python']}, drake "
              f"{record['machine'].get('drake', 'not recorded')}.  Targets:", ""]
    lines += [f"- {line}" for line in module.target_lines(record)]
    return lines + ["", module.step_line(record), ""]


def cenic_lines(record) -> list[str]:
    lines = [".. list-table:: ``benchmarks/bench_cenic.json``", "   :header-rows: 1", "",
             "   * - CENIC setup", "     - wall time over SAP's",
             "     - end-effector from the SAP run after 1 s"]
    for name, row in record["setups"].items():
        lines += [f"   * - {name}", f"     - {row['over_sap']:.2f}x",
                  f"     - {row['distance_after_1s_m'] * 1e3:.3f} mm"]
    return lines + ["", f"SAP: {record['sap_wall_s']:.2f} s for {record['duration_s']:g} s "
                        f"simulated; drake {record['machine']['drake']}, Python "
                        f"{record['machine']['python']}.", ""]


class BenchmarkRecords(SphinxDirective):
    required_arguments = 1  # simulation | contact | cenic
    optional_arguments = 1  # the record's file name, if not the kind's default

    def run(self):
        kind = self.arguments[0]
        name = self.arguments[1] if len(self.arguments) > 1 else {
            "simulation": "bench_simulation.json", "contact": "bench_contact.json",
            "cenic": "bench_cenic.json"}[kind]
        path = ROOT / name
        self.env.note_dependency(str(path))
        record = json.loads(path.read_text())
        lines = {"simulation": simulation_lines, "contact": contact_lines,
                 "cenic": cenic_lines}[kind](record)
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(StringList(lines, source=name), 0, node)
        return node.children


def setup(app):
    app.add_directive("benchmark-records", BenchmarkRecords)
    return {"parallel_read_safe": True, "version": "1"}
