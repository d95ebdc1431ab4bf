# Quick start: `make demo` and `make test` work on a fresh machine.
#   make demo        the paper scenario into results/paper/
#   make test        the whole test suite (it builds the documentation site too)
#   make docs        the documentation site into docs/_build/html/ (warnings are errors)
#   make notebooks   JupyterLab on notebooks/, with the package's kernel
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
NOTEBOOK_STAMP := $(VENV)/.notebooks

.PHONY: demo test bench docs notebooks clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[test,bench,docs]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/pathfollow-drake run --scenario paper
	@echo "More: 'make notebooks' opens the tutorials in JupyterLab; 'make docs' builds the site (docs/_build/html/index.html)."

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_simulation.py

docs: $(STAMP)
	$(BIN)/python -m sphinx -W --keep-going -E -q -b html docs docs/_build/html
	@echo "The site: docs/_build/html/index.html"

$(NOTEBOOK_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[notebooks]"
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (pathfollow_drake)"
	touch $(NOTEBOOK_STAMP)

notebooks: $(NOTEBOOK_STAMP)
	$(BIN)/jupyter lab notebooks/

clean:
	rm -rf $(VENV) results build dist *.egg-info docs/_build
