# smoothstack -- the two commands of the README:
#   make demo   the paper's experiment (Section VI) and its torque-level counterpart: the reports
#   make test   the linters, then every test: C++ (GoogleTest) and Python (pytest)
#   make soak   10 minutes of random operations at 1 kHz: memory and logs stay bounded
# Both create or refresh the virtual environment .venv and install smoothstack (editable).

PYTHON  ?= python3
VENV    := .venv
PY      := $(VENV)/bin/python
PIP     := $(PY) -m pip
DEPS    := $(VENV)/.deps-installed
BUILT   := $(VENV)/.smoothstack-built
CPP_BUILD := build/cpp
JOBS    ?= 2
# example-robot-data's URDFs, for the C++ robot tests.
ROBOTS_DIR = -DSMOOTHSTACK_ROBOTS_DIR="$$($(PY) -m cmeel cmake)/share/example-robot-data/robots"
TALOS_FILES = "$$($(PY) -m cmeel cmake)/share/example-robot-data/robots/talos_data/robots/talos_reduced.urdf" \
  "$$($(PY) -m cmeel cmake)/share/example-robot-data/robots/talos_data/srdf/talos.srdf"
SOURCES := $(shell find cpp bindings -name '*.cpp' -o -name '*.hpp' -o -name 'CMakeLists.txt' 2>/dev/null) CMakeLists.txt pyproject.toml \
  $(shell find python -type d -not -name __pycache__ 2>/dev/null)

.PHONY: demo test test-cpp test-sanitize test-python test-package install bench soak lint format stubs clean

$(PY):
	$(PYTHON) -m venv $(VENV)

# Build and runtime dependencies, refreshed when pyproject.toml changes: its build-system
# requires, the library's dependencies, and the app and test extras (the same requirements as
# pyproject.toml's; tests/python/test_extras.py checks that they stay so).
BUILD_REQS := "scikit-build-core>=0.10" "nanobind>=2.4" "cmeel-eigen>=3.4" "libpinocchio[build]==4.1.0"
LIB_REQS   := "numpy>=1.24" "pin==4.1.0" "libpinocchio==4.1.0" "example-robot-data-loaders>=4.1"
APP_REQS   := "pyyaml>=6.0" "matplotlib>=3.7" "jinja2>=3.1" "meshcat>=0.3.2" "tqdm>=4.66" "mujoco>=3.2"
TEST_REQS  := "pytest>=7" "pytest-xdist>=3.5" "hypothesis>=6.100" "ruff==0.17.7" "clang-format==23.1.5" "proxsuite>=0.6" "daqp==0.11.0"
$(DEPS): pyproject.toml | $(PY)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet $(BUILD_REQS) $(LIB_REQS) $(APP_REQS) $(TEST_REQS)
	touch $@

# Editable install; the build directory is kept, so a rebuild is incremental. The package's
# folders are prerequisites: the editable install lists the modules, so a file added or
# removed under python/ (a folder's time changes) reinstalls it. Where the C++ suite's
# Release build exists (make test-cpp, which `make test` runs first), the extension links its
# libraries (installed to build/install) instead of compiling the core a second time; on a
# fresh clone (make demo) it compiles them itself.
CORE_PREFIX = $(CURDIR)/build/install
# The C++ suite's Release libraries, brought up to date and installed to $(CORE_PREFIX): run
# before the editable install or the wheel links them.
INSTALL_CORE = cmake --build $(CPP_BUILD) -j $(JOBS) --target smoothstack_core smoothstack_robot && \
  cmake --install $(CPP_BUILD) --prefix $(CORE_PREFIX) >/dev/null
$(BUILT): $(DEPS) $(SOURCES)
	@if [ -f $(CPP_BUILD)/build.ninja ]; then \
	  echo "linking the C++ libraries of $(CPP_BUILD)"; \
	  $(INSTALL_CORE) && \
	  $(PIP) install --quiet --no-build-isolation --no-deps -e . \
	    --config-settings=cmake.define.SMOOTHSTACK_CORE_PREFIX=$(CORE_PREFIX); \
	else \
	  $(PIP) install --quiet --no-build-isolation --no-deps -e . \
	    --config-settings=cmake.define.SMOOTHSTACK_CORE_PREFIX=; fi
	touch $@

install: $(BUILT)

# The paper's experiment is a scenario file; the report is the command line's.
demo: install
	$(PY) -m smoothstack compare scenarios/paper_talos.yaml --tracking -o reports/paper
	$(PY) -m smoothstack compare scenarios/talos_torque.yaml -o reports/torque

# GoogleTest comes from Debian (libgtest-dev); installed here if missing (CI runs as root).
$(CPP_BUILD)/build.ninja: $(DEPS) cpp/CMakeLists.txt
	@if [ ! -f /usr/include/gtest/gtest.h ] && [ ! -f /usr/local/include/gtest/gtest.h ]; then \
	  echo "GoogleTest not found: installing libgtest-dev"; \
	  (apt-get update -qq && apt-get install -y -qq libgtest-dev) >/dev/null; fi
	cmake -S cpp -B $(CPP_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DSMOOTHSTACK_BUILD_TESTS=OFF -DSMOOTHSTACK_BUILD_MALLOC_TESTS=ON \
	  -DSMOOTHSTACK_BUILD_BENCHMARKS=ON \
	  -DCMAKE_PREFIX_PATH="$$($(PY) -m cmeel cmake)" $(ROBOTS_DIR) >/dev/null

# The Release build: the libraries that the Python package links, the benchmarks, the
# no-allocation test, which checks those libraries as they are built, and the regression test
# (both replace malloc: not under the sanitizers). The C++ suites are compiled once, under the
# sanitizers (test-sanitize); `cmake -DSMOOTHSTACK_BUILD_TESTS=ON build/cpp` adds them here
# too, for a quick edit-test loop (ctest runs them in seconds).
test-cpp: $(CPP_BUILD)/build.ninja
	cmake --build $(CPP_BUILD) -j $(JOBS)
	cd $(CPP_BUILD) && ctest --output-on-failure -j $(JOBS)
	@# The CMake package: install the core, then build and run a C++ user of it.
	cmake --install $(CPP_BUILD) --prefix $(CORE_PREFIX) >/dev/null
	cmake -S examples/cpp -B build/cpp-example -G Ninja \
	  -DCMAKE_PREFIX_PATH="$(CORE_PREFIX);$$($(PY) -m cmeel cmake)" >/dev/null
	cmake --build build/cpp-example
	./build/cpp-example/swap_example
	./build/cpp-example/paper_schedule $(TALOS_FILES)

# The C++ suites (core, threads and robot) under AddressSanitizer + UBSan, in a
# Debug build (Eigen's and our assertions live; the core at -O1), and the thread test under
# TSan (a program of its own: the TSan build compiles the core and that file only). The TSan
# build and run go on beside the ASan build, one job (the ASan build leaves a core idle at its
# end); its output follows the ASan shards', and either failing fails the target.
SAN_FLAGS = -G Ninja -DCMAKE_BUILD_TYPE=Debug -DSMOOTHSTACK_BUILD_TESTS=ON \
  -DCMAKE_PREFIX_PATH="$$($(PY) -m cmeel cmake)" $(ROBOTS_DIR)
SAN_PROGRAMS = smoothstack_tests smoothstack_thread_tests smoothstack_robot_tests
TSAN_LOG := build/cpp-tsan.log
test-sanitize: $(CPP_BUILD)/build.ninja
	@rm -f $(TSAN_LOG); \
	( cmake -S cpp -B build/cpp-tsan $(SAN_FLAGS) -DSMOOTHSTACK_SANITIZE=thread >/dev/null && \
	  cmake --build build/cpp-tsan -j 1 --target smoothstack_thread_tests && \
	  TSAN_OPTIONS=halt_on_error=1 ./build/cpp-tsan/smoothstack_thread_tests --gtest_brief=1 \
	) > $(TSAN_LOG) 2>&1 & tsan=$$!; \
	cmake -S cpp -B build/cpp-asan $(SAN_FLAGS) -DSMOOTHSTACK_SANITIZE=address,undefined >/dev/null && \
	cmake --build build/cpp-asan -j $(JOBS) --target $(SAN_PROGRAMS); status=$$?; \
	if [ $$status = 0 ]; then \
	  : "Each program as $(JOBS) GoogleTest shards run at once (every test runs once, in one"; \
	  : "shard); the shards' output follows, and any failing shard fails the target."; \
	  rm -f build/cpp-asan/*.shard*.log; pids=""; \
	  for t in $(SAN_PROGRAMS); do \
	    i=0; while [ $$i -lt $(JOBS) ]; do \
	      GTEST_TOTAL_SHARDS=$(JOBS) GTEST_SHARD_INDEX=$$i UBSAN_OPTIONS=halt_on_error=1 \
	        ./build/cpp-asan/$$t --gtest_brief=1 > build/cpp-asan/$$t.shard$$i.log 2>&1 & \
	      pids="$$pids $$!"; i=$$((i + 1)); done; done; \
	  for p in $$pids; do wait $$p || status=1; done; \
	  for f in build/cpp-asan/*.shard*.log; do echo "== $$f"; cat $$f; done; fi; \
	wait $$tsan || status=1; echo "== $(TSAN_LOG) (ThreadSanitizer)"; cat $(TSAN_LOG); \
	exit $$status

# The replay's browser smoke test needs Chromium (Debian's package, software WebGL): it is
# installed if missing where we can (root with apt-get, as in CI); elsewhere the test is
# skipped and -rs prints why.
test-python: install
	@if ! command -v chromium >/dev/null 2>&1 && [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "Chromium not found: installing it for the 3D replay's browser test"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) >/dev/null 2>&1 \
	    || echo "  could not install Chromium: the browser test will be skipped"; fi
	$(PY) -m pytest -q -rs -n $(JOBS) --dist loadscope --durations=15

# The wheel, built once (an isolated build from PyPI), installed into two fresh virtual
# environments: with the app extra, the README's examples and the command line from the
# installed package alone; without extras, the library alone (no pyyaml, matplotlib, meshcat
# imported; the command line names the extra it needs). Where the C++ suite's Release build
# exists (`make test` runs test-cpp first), its libraries (static, position-independent) are
# brought up to date and the wheel's extension links them, as the editable install does,
# instead of compiling the core a third time; the wheel holds the extension only either way.
PKG_VENV := build/pkg-venv
LIB_VENV := build/pkg-venv-lib
PKG_WHEELS := build/pkg-wheels
test-package: $(DEPS)
	rm -rf $(PKG_VENV) $(LIB_VENV) $(PKG_WHEELS) build/pkg-build
	$(PYTHON) -m venv $(PKG_VENV)
	$(PKG_VENV)/bin/python -m pip install --quiet --upgrade pip
	@core=""; if [ -f $(CPP_BUILD)/build.ninja ]; then $(INSTALL_CORE) || exit 1; \
	  core="--config-settings=cmake.define.SMOOTHSTACK_CORE_PREFIX=$(CORE_PREFIX)"; fi; \
	echo "building the wheel $${core:+(linking $(CORE_PREFIX))}"; \
	$(PKG_VENV)/bin/python -m pip wheel --quiet --no-deps --config-settings=build-dir=build/pkg-build \
	  $$core --wheel-dir $(PKG_WHEELS) .
	$(PKG_VENV)/bin/python -m pip install --quiet "$$(ls $(PKG_WHEELS)/smoothstack-*.whl)[app]"
	cd build && env -u LD_LIBRARY_PATH $(abspath $(PKG_VENV))/bin/python \
	  $(CURDIR)/tests/package/check_installed.py $(CURDIR)
	cd build && env -u LD_LIBRARY_PATH $(abspath $(PKG_VENV))/bin/smoothstack validate \
	  $(CURDIR)/scenarios/ur5_reach.yaml
	$(PYTHON) -m venv $(LIB_VENV)
	$(LIB_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(LIB_VENV)/bin/python -m pip install --quiet $(PKG_WHEELS)/smoothstack-*.whl
	cd build && env -u LD_LIBRARY_PATH $(abspath $(LIB_VENV))/bin/python \
	  $(CURDIR)/tests/package/check_library_only.py

# The stages of `make test`, run one after the other; .ci/stages.py prints the wall and CPU
# time of each at the end (CI's limit is 90 min; the target is 15 on an idle 2-core machine).
# test-package runs beside test-sanitize (`a+b`; its output follows): alone it left a core
# idle part of the time (pip's downloads and installs), as the sanitized builds' last
# compilations do. They share no build directory (test-package only installs build/cpp's
# libraries, up to date after test-cpp).
TEST_STAGES := lint test-cpp test-sanitize+test-package test-python
test:
	@$(PYTHON) .ci/stages.py $(MAKE) $(TEST_STAGES)

# The peers of the benchmark (pink, mink), installed beside pin without changing it.
BENCH_DEPS := $(VENV)/.bench-deps-installed
$(BENCH_DEPS): $(DEPS)
	$(PIP) install --quiet "pin-pink>=3" "mink>=0.0.5"
	touch $@

# The C++ peers (TSID, PlaCo) pin other Pinocchio versions: run.py runs each in its own
# virtual environment, build/bench/venv-<peer>, created from PyPI on first use and reused
# after (BENCH_ARGS=--no-peers skips them).
BENCH_ARGS ?=
bench: install $(BENCH_DEPS) $(CPP_BUILD)/build.ninja
	cmake --build $(CPP_BUILD) -j $(JOBS)
	$(PY) benchmarks/run.py $(BENCH_ARGS)

# Random operations on robot-free stacks and a torque-level stack (Solo-12) at 1 kHz simulated
# time for SOAK_MINUTES of wall clock (one core): RSS and every log must stay bounded
# (docs/performance.md, "Soak").
SOAK_MINUTES ?= 10
soak: install
	$(PY) benchmarks/soak.py --minutes $(SOAK_MINUTES) --torque

CXX_SOURCES = $(shell find cpp bindings examples/cpp benchmarks -name '*.cpp' -o -name '*.hpp' 2>/dev/null)

lint: $(DEPS)
	$(PY) -m ruff check python tests benchmarks examples
	$(PY) -m ruff format --check python tests benchmarks examples
	$(VENV)/bin/clang-format --dry-run --Werror $(CXX_SOURCES)

format: $(DEPS)
	$(PY) -m ruff format python tests benchmarks examples
	$(VENV)/bin/clang-format -i $(CXX_SOURCES)

stubs: install
	$(PY) bindings/stubs.py python/smoothstack/_core.pyi

clean:
	rm -rf build $(BUILT)
