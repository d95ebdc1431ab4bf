"""Sphinx configuration of the pathfollow_drake site (``make docs``).

Choices: Sphinx with MyST Markdown pages; MyST-NB renders the notebooks of
``notebooks/`` as tutorials without executing them (no kernel, no network, no pandoc);
``sphinx.ext.autodoc`` and ``autosummary`` build the API reference from the docstrings;
two small local extensions in ``_ext/`` draw the systems' port blocks
(``.. pydrake_system::``) and generate the scenario YAML reference from the dataclasses.
The build treats every warning as an error (``sphinx -W``).
"""

import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

project = "pathfollow_drake"
author = "pathfollow_drake contributors"
copyright = "pathfollow_drake contributors, BSD-3-Clause"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.napoleon",
    "pydrake_system",
    "yaml_reference",
    "public_api",
    "benchmarks",
    "architecture",
]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "off"  # the tutorials as shipped; `make notebooks` runs them
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "_ext", "_generated"]

# docstrings are reST, with Google-style "Fields:" lists and numpydoc "Parameters"
napoleon_custom_sections = [("Fields", "params_style")]
# numpydoc types such as "(lower, upper), optional" become cross-references; a word
# that names two attributes (JointLimits.lower, JointLimitOverride.lower) is ambiguous
# and Sphinx would warn: such a word is not a type, so its ambiguity is not reported
suppress_warnings = ["ref.python"]
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False}
autosummary_generate = True

html_theme = "furo"
html_title = "pathfollow_drake"
html_static_path = []

# The tutorials are the notebooks of ../notebooks, copied in at every build (not kept in
# docs/), so the site always shows the notebooks that ship.
_TUTORIALS = HERE / "tutorials"
_TUTORIALS.mkdir(exist_ok=True)
for notebook in sorted((HERE.parent / "notebooks").glob("*.ipynb")):
    shutil.copyfile(notebook, _TUTORIALS / notebook.name)
