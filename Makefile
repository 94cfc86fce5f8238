# Two commands do all the set-up on a fresh machine (see README.md):
#   make demo   installs into .venv, then runs the main job (an evaluation of a shipped tree)
#   make test   installs into .venv, then runs the tests
PYTHON ?= python3.11
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install demo test bench clean

$(STAMP): pyproject.toml examples/himos_example_plugin/pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	# torch first and pinned: the CPU wheel, never the CUDA build
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[test]'
	# the example plug-in, so its entry points (a skill and a selector) are registered
	$(BIN)/pip install -q --no-deps -e examples/himos_example_plugin
	touch $(STAMP)

install: $(STAMP)

# The main job: the HIMOS tree (the shipped learned selector, policies/himos_selector, taking its
# most likely valid choice: better than sampling on the seen split, docs/results.md) on the
# unseen apartments, k = 1..3, one episode each, in two worker processes; resumable (run it
# again and it continues), table printed at the end.
demo: $(STAMP)
	$(BIN)/himos eval trees/himos.yaml --split unseen --objects 1,2,3 --episodes 1 --seeds 0 --workers 2 --out out/demo

# one test process per core (pytest-xdist), a test file per process at a time, so a file's
# module fixtures are built once; run a single file with plain pytest
test: $(STAMP)
	$(BIN)/python -m pytest -n auto --dist loadfile

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_world.py
	$(BIN)/python benchmarks/bench_mapping.py

clean:
	rm -rf $(VENV) out
