# Quick start: `make demo` and `make test` work on a fresh machine.
#   make demo        the paper scenario into results/paper/
#   make test        the whole test suite (it builds the documentation site too)
#   make test-oldest the whole suite again on the oldest supported pair, Python 3.11 with
#                    Drake 1.51 (.venv-oldest)
#   make docs        the documentation site into docs/_build/html/ (warnings are errors)
#   make notebooks   JupyterLab on notebooks/, with the package's kernel
#
# .venv takes the newest Python >= 3.12 the machine has (on PATH, or installed by pyenv),
# which gets the newest Drake; without one it falls back to Python 3.11, whose newest
# Drake is 1.51 (Drake 1.52 and later ship only Python 3.12+ wheels).  PYTHON=... chooses.
PYENV_ROOT_DIR := $(shell pyenv root 2>/dev/null)
# the first interpreter of these that runs (a pyenv shim of a version not selected does not)
find_python = $(firstword $(foreach v,$(1),$(foreach p,python$(v) \
    $(sort $(wildcard $(PYENV_ROOT_DIR)/versions/$(v).*/bin/python$(v))),\
    $(shell $(p) -c "import sys" >/dev/null 2>&1 && echo $(p)))))
ifeq ($(origin PYTHON),undefined)
PYTHON := $(or $(call find_python,3.13 3.12),$(call find_python,3.11),python3)
endif
ifeq ($(origin PYTHON_OLDEST),undefined)
PYTHON_OLDEST := $(or $(call find_python,3.11),python3.11)
endif
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
NOTEBOOK_STAMP := $(VENV)/.notebooks
OLDEST := .venv-oldest
OLDEST_STAMP := $(OLDEST)/.installed

.PHONY: demo test test-oldest bench docs notebooks clean

$(BIN)/python:
	@$(PYTHON) -c "import sys; v = sys.version_info[:2]; print(f'.venv: Python {v[0]}.{v[1]} ($(PYTHON))' + ('' if v >= (3, 12) else ': no Python 3.12 or newer found, so Drake 1.51, the newest for Python 3.11'))"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --progress-bar on -e ".[test,bench,docs]"
	@$(BIN)/python -c "import importlib.metadata as m, sys; print(f'installed: drake {m.version(\"drake\")} on Python {sys.version.split()[0]}')"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/pathfollow-drake run --scenario paper
	@echo "More: 'make notebooks' opens the tutorials in JupyterLab; 'make docs' builds the site (docs/_build/html/index.html)."

test: $(STAMP)
	$(BIN)/python -m pytest

$(OLDEST)/bin/python:
	$(PYTHON_OLDEST) -m venv $(OLDEST)
	$(OLDEST)/bin/python -m pip install --upgrade pip

$(OLDEST_STAMP): $(OLDEST)/bin/python pyproject.toml .ci/oldest-constraints.txt
	$(OLDEST)/bin/python -m pip install --progress-bar on -c .ci/oldest-constraints.txt -e ".[test,bench,docs]"
	@$(OLDEST)/bin/python -c "import importlib.metadata as m, sys; print(f'installed: drake {m.version(\"drake\")} on Python {sys.version.split()[0]}')"
	touch $(OLDEST_STAMP)

test-oldest: $(OLDEST_STAMP)
	$(OLDEST)/bin/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_simulation.py

docs: $(STAMP)
	$(BIN)/python -m sphinx -W --keep-going -E -q -b html docs docs/_build/html
	@echo "The site: docs/_build/html/index.html"

$(NOTEBOOK_STAMP): $(STAMP)
	$(BIN)/python -m pip install -e ".[notebooks]"
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (pathfollow_drake)"
	touch $(NOTEBOOK_STAMP)

notebooks: $(NOTEBOOK_STAMP)
	$(BIN)/jupyter lab notebooks/

clean:
	rm -rf $(VENV) $(OLDEST) results build dist *.egg-info docs/_build docs/_generated
