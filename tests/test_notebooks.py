"""Every notebook runs, in a short test mode, without error (and without Drake
deprecation warnings)."""

import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from nbconvert.exporters import PythonExporter

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.ipynb"))
PREAMBLE = (
    "import warnings\n"
    "from pydrake.common.deprecation import DrakeDeprecationWarning\n"
    "warnings.simplefilter('error', DrakeDeprecationWarning)\n"
)


def test_there_are_notebooks():
    assert [p.stem[:2] for p in NOTEBOOKS] == ["01", "02", "03", "04", "05", "06"]


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(notebook, tmp_path):
    book = nbformat.read(notebook, as_version=4)
    assert all(not cell.get("outputs") for cell in book.cells if cell.cell_type == "code"), \
        "commit notebooks with outputs cleared"
    source, _ = PythonExporter().from_notebook_node(book)
    script = tmp_path / f"{notebook.stem}.py"
    script.write_text(PREAMBLE + source)
    env = dict(os.environ, PATHFOLLOW_NOTEBOOK_TEST="1", MPLBACKEND="Agg")
    # run from -c under another name: worker processes started by spawn (Dask's
    # LocalCluster) find no main file to re-run, as in a Jupyter kernel
    runner = f"import runpy; runpy.run_path({str(script)!r}, run_name='notebook')"
    proc = subprocess.run([sys.executable, "-c", runner], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
