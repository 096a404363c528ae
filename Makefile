# idmatte: the two commands of the README.
#   make demo   install what is missing, build, run the main job
#   make test   build if needed, run ctest and pytest
BUILD      ?= build
PYTHON     ?= /usr/bin/python3
JOBS       ?= $(shell nproc)
# The real-world sample files of the tests, in the repository (override to test another copy).
export IDMATTE_FIXTURES ?= $(abspath tests/data)

# Debian packages the build needs, and those only the tests need (Blender for the interop
# test, clang for the fuzz smoke run): tests that lack theirs say so loudly.
DEB_PACKAGES := cmake g++ make pkg-config libopenimageio-dev openimageio-tools libopenexr-dev \
    libopencolorio-dev pybind11-dev nlohmann-json3-dev libgtest-dev python3-dev python3-numpy \
    python3-pytest python3-openimageio python3-venv python3-aiohttp python3-pil \
    libdeflate-dev ccache
DEB_OPTIONAL :=
# Installed without their recommendations (python3-distributed's would bring scipy, pandas,
# numba and some 90 more packages that nothing here uses).
DEB_BARE :=
# The pytest suites: Python API, end-to-end CLI, README examples, bad-input corpus, the browser
# viewer (in headless Chromium). `make test PYTEST_SUITES=tests/cli CTEST_ARGS="-R Keyer"` runs
# fewer.
PYTEST_SUITES ?= tests/python tests/cli tests/docs tests/reliability tests/view
CTEST_ARGS    ?=

# The rank decoder's private OpenEXR (cmake/idmatte_fast_exr.cmake) is downloaded and compiled
# once, by $(BUILD); the fuzz and sanitizer builds link that copy (or, as $(BUILD) does when it
# is configured without it, Debian's). Read when a recipe runs, after $(BUILD) is configured.
BUILD_EXR_PREFIX = $(shell sed -n 's/^IDMATTE_FAST_EXR_INSTALL_DIR:INTERNAL=//p' $(BUILD)/CMakeCache.txt)
SHARED_EXR_ARGS = $(if $(BUILD_EXR_PREFIX),-DIDMATTE_FAST_EXR_PREFIX=$(BUILD_EXR_PREFIX),-DIDMATTE_FAST_EXR=OFF)

# Every build compiles through ccache (DEB_PACKAGES): a rebuild, another build directory of the
# same sources (tests/python/test_package.py builds the wheel beside $(BUILD)) or another clone
# gets back what was compiled once. Paths under the base directory are hashed relative to the
# build folder, so same-shaped build folders share their objects. The cache is ccache's own
# (CCACHE_DIR when set).
export CCACHE_BASEDIR ?= $(CURDIR)
CCACHE_ARGS := -DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache

include mk/fuzz.mk
include mk/sanitize.mk

.PHONY: all deps configure build shared-exr test demo bench clean

all: build

# Installs only what is missing, after one apt-get update, so a warm machine pays nothing.
missing = $(shell for p in $(1); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done)
deps:
	@need="$(call missing,$(DEB_PACKAGES))"; bare="$(call missing,$(DEB_BARE))"; \
	want="$(call missing,$(DEB_OPTIONAL))"; \
	if [ -n "$$need$$bare$$want" ]; then \
	    echo "installing: $$need $$bare $$want"; \
	    $(SUDO) apt-get update -q || exit 1; \
	    if [ -n "$$need" ]; then DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q $$need || exit 1; fi; \
	    if [ -n "$$bare" ]; then DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q \
	        --no-install-recommends $$bare || exit 1; fi; \
	    if [ -n "$$want" ]; then DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q $$want \
	        || echo "WARNING: could not install $$want: the tests that need them will say so"; fi; \
	fi

# Target-specific values reach the prerequisites, so `make test` installs these in the same run.
test: DEB_OPTIONAL += blender clang libclang-rt-14-dev
# The viewer's browser tests need these: required, so `make test` stops if they cannot be had
# (and tests/view fails, never skips, without them).
test: DEB_PACKAGES += chromium chromium-driver python3-selenium
# tests/python/test_dask.py runs idmatte.jobs on a dask.distributed LocalCluster (required too).
test: DEB_BARE += python3-distributed

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=$(PYTHON) $(CCACHE_ARGS)

configure: $(BUILD)/CMakeCache.txt

build: deps configure
	cmake --build $(BUILD) -j $(JOBS)

shared-exr: configure
	$(if $(BUILD_EXR_PREFIX),cmake --build $(BUILD) -j $(JOBS) --target openexr_fast)

# Every suite runs even when one fails (the target fails if any did), and the time each took
# is printed at the end (mk/timed.py). The fuzz build compiles behind the suites, niced, on the
# CPU they leave idle (pytest runs one test at a time), and the fuzz smoke runs as soon as it
# is built, beside the last suites: it runs for a fixed time, so sharing the CPU costs it
# executions, not seconds. Its report is printed after the suites.
TEST_TIMES = $(abspath $(BUILD))/test-times.txt
TIMED = $(PYTHON) mk/timed.py $(TEST_TIMES)
FUZZ_LOG = $(BUILD)/fuzz-smoke.log
test: deps build
	@rm -f $(TEST_TIMES) $(FUZZ_LOG); status=0; start=$$(date +%s); fuzz=; \
	if command -v $(FUZZ_CXX) >/dev/null 2>&1; then \
	    { $(TIMED) "fuzz-build (behind)" -- nice -n 10 $(MAKE) --no-print-directory fuzz-build \
	          >$(BUILD)/fuzz-build.log 2>&1 || { tail -n 40 $(BUILD)/fuzz-build.log; exit 1; }; \
	      $(TIMED) "fuzz-smoke (behind)" -- nice -n 10 $(MAKE) --no-print-directory fuzz-smoke \
	          >$(FUZZ_LOG) 2>&1; } & fuzz=$$!; \
	fi; \
	$(TIMED) ctest -- ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS) --timeout 600 \
	    $(CTEST_ARGS) || status=1; \
	for suite in $(PYTEST_SUITES); do \
	    PYTHONPATH=$(abspath $(BUILD))/python IDMATTE_BUILD=$(abspath $(BUILD)) \
	        $(TIMED) $$suite -- $(PYTHON) -m pytest -q -rs $$suite || status=1; \
	done; \
	if [ -n "$$fuzz" ]; then \
	    wait $$fuzz || status=1; \
	    if [ -f $(FUZZ_LOG) ]; then cat $(FUZZ_LOG); fi; \
	else \
	    $(TIMED) fuzz-smoke -- $(MAKE) --no-print-directory fuzz-smoke || status=1; \
	fi; \
	echo "== make test: $$(( $$(date +%s) - start )) s in all; each suite:"; $(TIMED); \
	exit $$status

demo: build
	@bash examples/demo.sh $(BUILD)

# The performance table of issue 11 (not part of `make test`): bench/run_bench.py generates its
# inputs, installs cryptomatte-api into a venv of its own and prints the ratios against the goals.
BENCH_DIR ?= /tmp/idmatte_bench
bench: build
	PYTHONPATH=$(abspath $(BUILD))/python IDMATTE_BUILD=$(abspath $(BUILD)) \
	    $(PYTHON) bench/run_bench.py --build $(abspath $(BUILD)) --workdir $(BENCH_DIR) \
	    --json $(BENCH_DIR)/bench.json $(BENCH_ARGS)

clean:
	rm -rf $(BUILD) $(BUILD)-wheel demo
