# Two commands do all the set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# habitat-lab goes into a second venv with its own pins (numpy 1.26.4, opencv-python): never into .venv.
HABITAT_LAB ?= habitat-lab==0.3.320260507
HVENV := .venv-habitat
HSTAMP := $(HVENV)/.installed

.PHONY: demo test lint bench clean venv

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[dev,ros2]"
	touch $(STAMP)

$(HSTAMP): pyproject.toml tests/habitat/constraints.txt
	$(PYTHON) -m venv $(HVENV)
	$(HVENV)/bin/python -m pip install --quiet --upgrade pip
	$(HVENV)/bin/python -m pip install --quiet "$(HABITAT_LAB)"
	$(HVENV)/bin/python -m pip install --quiet -c tests/habitat/constraints.txt -e ".[gym,vlm]" pytest pytest-xdist hypothesis
	touch $(HSTAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/semnav demo --out runs/demo

# The main suite on current numpy; then, beside habitat-lab's pins (numpy 1.26), the habitat tests and the unit tests.
test: $(STAMP) $(HSTAMP)
	$(BIN)/python -m pytest -q -n 2 tests
	$(HVENV)/bin/python -m pytest -q -n 2 tests/habitat tests/unit

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/semnav bench sim

clean:
	rm -rf $(VENV) $(HVENV) runs .pytest_cache .mypy_cache .ruff_cache
