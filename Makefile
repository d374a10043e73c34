# Two entry points: `make demo` (the paper's scenario through the DDS graph) and `make test`.
# Each creates the virtual environment .venv on first use (ROS 2 Jazzy from PyPI wheels).
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench venv clean

$(STAMP): setup.py setup.cfg package.xml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade 'pip>=23' 'setuptools>=64,<80' wheel
	$(BIN)/python -m pip install --quiet -e '.[ros,test,paper]'
	@touch $@

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/msm_graph

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/run_all.py

clean:
	rm -rf build install log .pytest_cache *.egg-info
