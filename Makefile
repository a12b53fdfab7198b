# Every target creates the local virtual environment .venv on first use, so a fresh
# machine needs only python3 (>= 3.11) and pip. `make demo` installs only what the main job
# needs (the runtime dependencies); `make test`, `make docs` and `make lint` add the test
# and docs extras. Every install is pinned to the tested versions in constraints.txt
# (DEVELOPING.md says how to refresh them); `make test-latest` tries the newest ones instead.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
RUNTIME := $(VENV)/.runtime-stamp
DEV     := $(VENV)/.dev-stamp
CONSTRAINTS ?= constraints.txt
# pytest-timeout (test extra): a test, fixtures included, still running after 20 min is hung,
# not slow (the slowest, the report's all-studies fixture in test_report.py, took 631 s on 2
# cores at a load average of 12-17); the tests that start servers or clusters set their
# own, shorter timeouts.
export PYTEST_TIMEOUT ?= 1200
# pytest-xdist (test extra): one worker process per core, each test file on one worker (its
# module fixtures, such as the report's all-studies build, are then built once). JOBS=1
# runs the suite in this process instead.
JOBS ?= auto
PYTEST  = $(BIN)/python -m pytest $(if $(filter 1,$(JOBS)),,-n $(JOBS) --dist loadfile)
LATEST  ?= .venv-latest

# The second configuration of the suite: what differs between machines without changing
# the installed versions -- one BLAS/OpenMP thread instead of one per core (other summation
# orders in matrix products), one Numba thread, Numba code generated for a generic x86-64 /
# AArch64 CPU instead of this one (no AVX2/FMA: other instruction selection), compiled into
# an empty cache of its own (as on a fresh machine), and a fixed hash seed (other set and
# dict-of-set orders than a random one gives).
SECOND_ENV := OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 OMP_NUM_THREADS=1 \
	NUMBA_NUM_THREADS=1 NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=$(abspath $(VENV))/numba-cache-second \
	PYTHONHASHSEED=1
# The compiled physics run as plain Python (every @njit function is then the Python function
# it decorates): the tests of the physics, the compiled kernel, the closed loop and the
# reference results, which compare the compiled code with the Python models.
PLAIN_TESTS := tests/test_rotor.py tests/test_thruster.py tests/test_vehicle.py tests/test_controller.py \
	tests/test_current_limit.py tests/test_simulation_kernel.py tests/test_simulation.py \
	tests/test_reference_results.py tests/test_box_qp.py tests/test_priority_qp.py \
	tests/test_lti_compiled.py \
	tests/test_t200_vehicle.py

.PHONY: demo quick test test-second test-plain test-latest docs bench lint clean

# The runtime environment, and the compiled closed loop built into Numba's cache once here
# (a few seconds) instead of in the first simulation.
$(RUNTIME): pyproject.toml $(CONSTRAINTS)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c $(CONSTRAINTS) -e .
	$(BIN)/python -m auvctl.simulation.kernel
	touch $(RUNTIME)

$(DEV): $(RUNTIME)
	$(BIN)/python -m pip install --quiet -c $(CONSTRAINTS) -e '.[test,docs]'
	touch $(DEV)

## demo: the main job -- reproduce the paper and our comparisons as a report in out/report
## (prints each study's time and the total, installation included: MAKE_START is read when
## make starts, before the environment is built)
MAKE_START := $(shell date +%s)
demo: $(RUNTIME)
	@$(BIN)/auvctl report --out out/report --overwrite; status=$$?; \
	echo "make demo: $$(( $$(date +%s) - $(MAKE_START) )) s in all, installation included"; \
	exit $$status

## quick: the short version of the report in out/report-quick
quick: $(RUNTIME)
	$(BIN)/auvctl report --quick --out out/report-quick --overwrite

## test: the whole test suite
test: $(DEV)
	$(PYTEST)

## test-second: the whole suite again in the second configuration (SECOND_ENV above)
test-second: $(DEV)
	rm -rf $(VENV)/numba-cache-second
	env $(SECOND_ENV) $(PYTEST)

## test-plain: the physics, kernel, simulation and reference tests with Numba's JIT off
test-plain: $(DEV)
	env NUMBA_DISABLE_JIT=1 $(PYTEST) $(PLAIN_TESTS)

## test-latest: the suite on the newest versions pip finds, in a separate $(LATEST)
test-latest:
	rm -rf $(LATEST)
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install --quiet --upgrade pip
	$(LATEST)/bin/python -m pip install --quiet --upgrade --upgrade-strategy eager \
		-e '.[test,docs]'
	$(LATEST)/bin/python -m pip freeze --exclude-editable > $(LATEST)/versions.txt
	# Its own Numba cache: the versions differ from .venv's.
	env NUMBA_CACHE_DIR=$(abspath $(LATEST))/numba-cache $(LATEST)/bin/python -m pytest \
		$(if $(filter 1,$(JOBS)),,-n $(JOBS) --dist loadfile)

## docs: the Sphinx documentation in docs/_build/html (warnings are errors; examples re-run)
docs: $(DEV)
	# Gallery figures are re-made every time: sphinx-gallery only re-runs an example whose
	# own file changed, so a change in the library would otherwise leave stale figures.
	rm -rf docs/auto_examples docs/gen_modules
	$(BIN)/sphinx-build -W --keep-going -b html docs docs/_build/html

## bench: the benchmark scripts; results go to docs/benchmarks/
bench: $(RUNTIME)
	$(BIN)/python analysis/bench_allocation.py
	$(BIN)/python analysis/bench_simulation.py
	$(BIN)/python analysis/bench_speed.py --campaign --report

lint: $(DEV)
	$(BIN)/ruff check auvctl analysis tests

clean:
	rm -rf $(VENV) $(LATEST) out docs/_build docs/gallery docs/auto_examples
