"""The documentation: the site builds with warnings as errors and covers the package;
every code block of the README and of the site runs as written, from a temporary
folder outside the repository.

Fenced blocks by language:
- ``python``: run as a script (``python block.py``) in an empty temporary folder;
- ``bash``: run by ``bash -e`` there, with the console script on ``PATH``;
- ``console``: commands for a clone of the repository (``make demo``, ``make test``,
  ``make docs``, ``make notebooks``): not run here (``make test`` is this suite, run by
  ``.ci/run``; ``test_make_targets_exist`` checks that each named target exists);
- ``text``: output shown for illustration; ``yaml``: fragments of scenario files (the
  scenario reference is generated from the dataclasses); ``eval-rst``, ``toctree``:
  Sphinx directives.
Any other language fails ``test_every_block_has_a_known_language``, so a block cannot
escape being run by a typo in its language.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import pathfollow_drake

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md", *sorted(p for p in DOCS.rglob("*.md") if "_build" not in p.parts)]
RUN = {"python", "bash"}
KNOWN = RUN | {"console", "text", "yaml", "{eval-rst}", "{toctree}"}
FENCE = re.compile(r"^```(\S*)[^\n]*\n(.*?)^```\s*$", re.S | re.M)


def blocks(page: Path):
    """``(language, code, line)`` of every fenced block of a Markdown page."""
    text = page.read_text()
    return [(m.group(1), m.group(2), text[:m.start()].count("\n") + 1)
            for m in FENCE.finditer(text)]


def runnable():
    for page in PAGES:
        for k, (lang, code, line) in enumerate(blocks(page)):
            if lang in RUN:
                yield pytest.param(lang, code, id=f"{page.relative_to(ROOT)}:{line}")


def test_there_are_blocks_to_run():
    ids = [p.id for p in runnable()]
    assert any(i.startswith("README.md") for i in ids)
    assert sum(i.startswith("docs/") for i in ids) >= 15


def test_every_block_has_a_known_language():
    unknown = [(p.name, line, lang) for p in PAGES for lang, _, line in blocks(p)
               if lang not in KNOWN]
    assert not unknown, f"fenced blocks of unknown language: {unknown}"


def test_make_targets_exist():
    makefile = (ROOT / "Makefile").read_text()
    for page in PAGES:
        for lang, code, _ in blocks(page):
            if lang != "console":
                continue
            for target in re.findall(r"^make (\w+)", code, re.M):
                assert re.search(rf"^{target}:", makefile, re.M), (page.name, target)


def test_readme_links_point_at_files():
    text = (ROOT / "README.md").read_text()
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert links and all((ROOT / link).exists() for link in links), \
        [link for link in links if not (ROOT / link).exists()]


@pytest.mark.slow
@pytest.mark.parametrize("lang, code", list(runnable()))
def test_block_runs_as_written(lang, code, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg",
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    if lang == "python":
        (tmp_path / "block.py").write_text(code)
        command = [sys.executable, "block.py"]
    else:
        command = ["bash", "-e", "-c", code]
    proc = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=300, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, (proc.stdout[-2000:], proc.stderr[-4000:])
    assert not str(tmp_path).startswith(str(ROOT))


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                           "-b", "html", str(DOCS), str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-6000:]
    return out


@pytest.mark.slow
def test_site_builds_with_every_public_name(site):
    api = (site / "api.html").read_text()
    missing = [n for n in pathfollow_drake.__all__
               if f'id="pathfollow_drake.{n}"' not in api]
    assert not missing, f"public names missing from the API reference: {missing}"


def _port_spec(doc: str) -> dict:
    """The YAML body of a docstring's ``.. pydrake_system::`` directive."""
    import yaml

    lines = doc.split(".. pydrake_system::", 1)[1].splitlines()[1:]
    body = [ln for ln in lines if ln.strip()]
    indent = len(body[0]) - len(body[0].lstrip())
    spec = []
    for ln in lines:
        if ln.strip() and len(ln) - len(ln.lstrip()) < indent:
            break
        spec.append(ln[indent:])
    return yaml.safe_load("\n".join(spec))


def _drawn_blocks(html: str) -> dict:
    """name -> (left side, right side) of every drawn port block of a page."""
    out = {}
    for block in re.findall(r'<table class="pydrake-system".*?<!-- /pydrake-system -->', html,
                            re.S):
        box = re.search(r'<td class="pydrake-box"[^>]*>([^<]*)</td>', block)
        out[box.group(1)] = (block[:box.start()], block[box.end():])
    return out


@pytest.mark.slow
def test_site_draws_every_port_block(site):
    """Each public system with a port block in its docstring is drawn as a box, its
    input ports on the left (arrows in), its output ports on the right (arrows out)."""
    import html

    drawn = _drawn_blocks((site / "api.html").read_text())
    specs = [_port_spec(getattr(pathfollow_drake, n).__doc__)
             for n in pathfollow_drake.__all__
             if ".. pydrake_system::" in (getattr(pathfollow_drake, n).__doc__ or "")]
    assert len(specs) >= 7
    for spec in specs:
        left, right = drawn[spec["name"]]
        for port in spec.get("input_ports", []):
            assert f"{html.escape(port)}&nbsp;&rarr;" in left, (spec["name"], port)
        for port in spec.get("output_ports", []):
            assert f"&rarr;&nbsp;{html.escape(port)}" in right, (spec["name"], port)


@pytest.mark.slow
def test_site_lists_every_scenario_field(site):
    """The YAML reference is generated from the dataclasses: every field of the Scenario
    and of every config type under it is on the scenarios page."""
    import dataclasses
    import typing

    page = (site / "guide" / "scenarios.html").read_text()

    def configs(tp, seen):
        if isinstance(tp, type) and dataclasses.is_dataclass(tp) and tp not in seen:
            seen.add(tp)
            for f in dataclasses.fields(tp):
                configs(typing.get_type_hints(tp).get(f.name, f.type), seen)
        for arg in typing.get_args(tp):
            configs(arg, seen)
        return seen

    types = configs(pathfollow_drake.Scenario, set())
    assert len(types) >= 10
    for tp in types:
        assert re.search(rf'<p class="rubric"[^>]*>{tp.__name__}</p>', page), tp.__name__
        for f in dataclasses.fields(tp):
            assert f'<span class="pre">{f.name}</span>' in page, (tp.__name__, f.name)


@pytest.mark.slow
def test_site_renders_the_notebooks_and_the_records(site):
    notebooks = sorted(p.stem for p in (ROOT / "notebooks").glob("*.ipynb"))
    assert notebooks and all((site / "tutorials" / f"{n}.html").is_file() for n in notebooks)
    import json

    record = json.loads((ROOT / "benchmarks" / "bench_simulation.json").read_text())
    perf = (site / "guide" / "performance.html").read_text()
    assert f"{record['continuous']['wall_over_floor']:.2f}x" in perf
    assert f"{record['spline_over_line']:.2f}" in perf


def yaml_blocks():
    for page in PAGES:
        for lang, code, line in blocks(page):
            if lang == "yaml":
                yield pytest.param(code, id=f"{page.relative_to(ROOT)}:{line}")


@pytest.mark.parametrize("code", list(yaml_blocks()))
def test_yaml_block_is_a_valid_scenario_or_study(code):
    """Each YAML fragment of the documents loads, typed, as a Scenario (or a Study) with
    Drake's yaml_load_typed: its fields and tags exist and its values have their types,
    in the current form (no deprecation warning)."""
    import dataclasses
    import warnings

    import yaml
    from pydrake.common.yaml import yaml_load_typed

    from pathfollow_drake.study import Study

    class Tagged(yaml.SafeLoader):
        pass

    Tagged.add_multi_constructor("!", lambda loader, tag, node: None)
    keys = set(yaml.load(code, Loader=Tagged))
    for schema in (pathfollow_drake.Scenario, Study):
        if keys <= {f.name for f in dataclasses.fields(schema)}:
            break
    else:
        pytest.fail(f"fields of neither a Scenario nor a Study: {sorted(keys)}")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value = yaml_load_typed(schema=schema, data=code)
    assert isinstance(value, schema)
    if schema is pathfollow_drake.Scenario and "path" in keys:
        from pathfollow_drake.scenario import make_path

        assert make_path(value.path).length > 0


def test_readme_contact_table_is_the_record():
    """The README's contact table and targets are what ``bench_contact.py --table``
    makes of ``benchmarks/bench_contact.json``: a number in the README is the record's,
    and every target of the record is stated, met or not."""
    import importlib.util
    import json

    spec = importlib.util.spec_from_file_location(
        "bench_contact", ROOT / "benchmarks" / "bench_contact.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    record = json.loads((ROOT / "benchmarks" / "bench_contact.json").read_text())
    assert bench.markdown_table(record) in (ROOT / "README.md").read_text()
    assert len(record["targets"]) == 5 and set(record["targets"]) == set(bench.TARGETS)


@pytest.mark.slow
def test_the_architecture_page_shows_the_layers_drawn_from_the_code(site):
    """The page links the picture the build drew from the import graph, and names every
    subpackage of the layers the import test enforces."""
    sys.path.insert(0, str(DOCS / "_ext"))
    import architecture

    page = (site / "architecture.html").read_text()
    assert "_images/architecture.png" in page
    assert (site / "_images" / "architecture.png").stat().st_size > 10_000
    for layer in architecture.LAYERS:
        for name in layer:
            assert f'<span class="pre">{name}/</span>' in page, name
