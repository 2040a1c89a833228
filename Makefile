# The two front-door commands of the README, each from a fresh clone:
#   make reproduce   creates .venv, installs the package, runs the main job
#   make test        creates .venv, installs the package and test tools, runs the tests
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: reproduce test browser bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# The main job takes the optional compiled kernel (numba): the same numbers, about ten times faster.
$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[fast]'
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

reproduce: $(VENV)/.installed
	$(BIN)/doe reproduce

test: $(VENV)/.installed-test browser
	$(BIN)/python -m pytest -q -n auto --dist loadgroup

# The prediction profiler's test drives a real headless Chromium (Debian's package): installed here when it is
# missing and we may (root with apt-get); otherwise that test skips, or fails under CI=true.
browser:
	@if [ ! -x /usr/bin/chromium ] && [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
		echo "installing chromium for the profiler's browser test"; \
		apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; fi

bench: $(VENV)/.installed-test
	$(BIN)/python benchmarks/bench_frf.py
	$(BIN)/python benchmarks/bench_population.py
	$(BIN)/python benchmarks/bench_calibration.py
	$(BIN)/python benchmarks/bench_exposure.py
	$(BIN)/python benchmarks/bench_general.py
	$(BIN)/python benchmarks/bench_designs.py
	$(BIN)/python benchmarks/bench_robust.py

clean:
	rm -rf $(VENV) build *.egg-info
