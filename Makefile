# The two commands of README.md. Each creates .venv and installs requirements.txt if needed.
#   make demo   run the main job on the shipped forehand
#   make test   run the test suite (ROS tests inside a private network namespace)
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench clean-venv

$(STAMP): requirements.txt constraints.txt setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt -c constraints.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	touch $@

demo: $(STAMP)
	ROS_AUTOMATIC_DISCOVERY_RANGE=$${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST} $(BIN)/swing-arm pipeline

test: $(STAMP)
	test/isolated.sh $(BIN)/python -m pytest -q $(PYTEST_ARGS)

# swing-arm bench (a few minutes; BENCH_ARGS=--quick for under one), live runs isolated as tests are.
bench: $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements-bench.txt -c constraints.txt
	test/isolated.sh $(BIN)/swing-arm bench $(BENCH_ARGS)

clean-venv:
	rm -rf $(VENV)
