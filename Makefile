# idmatte: the two commands of the README.
#   make demo   install what is missing, build, run the main job
#   make test   build if needed, run ctest and pytest
BUILD      ?= build
PYTHON     ?= /usr/bin/python3
JOBS       ?= $(shell nproc)
export IDMATTE_FIXTURES ?= $(abspath ../shared/fixtures)

# Debian packages the build and the tests need (Blender only for the interop test).
DEB_PACKAGES := cmake g++ make pkg-config libopenimageio-dev openimageio-tools libopenexr-dev \
    libopencolorio-dev pybind11-dev nlohmann-json3-dev libgtest-dev python3-dev python3-numpy \
    python3-pytest python3-openimageio python3-venv
DEB_TEST_PACKAGES := blender
# The pytest suites: Python API, end-to-end CLI, README examples, bad-input corpus.
PYTEST_SUITES := tests/python tests/cli tests/docs tests/reliability

.PHONY: all deps test-deps configure build test demo clean

all: build

# Installs only what is missing, with one apt-get update, so a warm machine pays nothing.
deps:
	@missing=$$(for p in $(DEB_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	    echo "installing:" $$missing; \
	    $(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q $$missing; \
	fi

test-deps: deps
	@missing=$$(for p in $(DEB_TEST_PACKAGES); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	    echo "installing:" $$missing; \
	    ( $(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q $$missing ) \
	    || echo "WARNING: could not install $$missing; the tests that need it will say so"; \
	fi

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=$(PYTHON)

configure: $(BUILD)/CMakeCache.txt

build: deps configure
	cmake --build $(BUILD) -j $(JOBS)

test: test-deps build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 600
	PYTHONPATH=$(abspath $(BUILD))/python IDMATTE_BUILD=$(abspath $(BUILD)) \
	    $(PYTHON) -m pytest -q -rs $(PYTEST_SUITES)

demo: build
	@bash examples/demo.sh $(BUILD)

clean:
	rm -rf $(BUILD) demo
