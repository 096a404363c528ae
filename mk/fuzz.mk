# Fuzzing (issue 6). Included from the top-level Makefile:
#   make fuzz FUZZ_SECONDS=N   run every libFuzzer target for N seconds each (one at a time)
#   make fuzz-smoke            replay tests/fuzz/regressions, then FUZZ_SMOKE_SECONDS per target,
#                              FUZZ_JOBS targets at once (each is single-threaded)
#   make fuzz-build            configure build-fuzz/ (clang, ASan + UBSan + libFuzzer) and build
#                              the targets and what they link, nothing else
# Corpora and crash artefacts live in $(FUZZ_BUILD)/fuzz/; seeds are generated there from the
# fixtures (tests/data/psyop, or $(IDMATTE_FIXTURES)/psyop) and the reliability corpus at run
# time, never stored in the repository.
FUZZ_BUILD         ?= build-fuzz
FUZZ_SECONDS       ?= 60
FUZZ_SMOKE_SECONDS ?= 20
FUZZ_JOBS          ?= $(shell nproc)
FUZZ_CC            ?= clang
FUZZ_CXX           ?= clang++
FUZZ_TARGETS       ?=
PYTHON             ?= /usr/bin/python3

.PHONY: fuzz fuzz-smoke fuzz-build fuzz-clean
# Seeds include scenes rendered by $(BUILD)'s command.
FUZZ_RUN = PYTHON=$(PYTHON) IDMATTE_CLI=$(abspath $(BUILD))/bin/idmatte \
    bash tests/fuzz/run.sh --build $(FUZZ_BUILD)

# The private OpenEXR is $(BUILD)'s (Makefile, SHARED_EXR_ARGS): uninstrumented, as it always was.
$(FUZZ_BUILD)/CMakeCache.txt: | shared-exr
	CC=$(FUZZ_CC) CXX=$(FUZZ_CXX) cmake -S . -B $(FUZZ_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	    -DIDMATTE_FUZZ=ON -DBUILD_SHARED_LIBS=OFF -DIDMATTE_BUILD_CLI=OFF -DIDMATTE_BUILD_PYTHON=OFF \
	    -DIDMATTE_BUILD_TESTS=OFF $(SHARED_EXR_ARGS) $(CCACHE_ARGS)

fuzz-build: shared-exr $(FUZZ_BUILD)/CMakeCache.txt
	cmake --build $(FUZZ_BUILD) -j $(FUZZ_JOBS) --target idmatte_fuzzers

fuzz: fuzz-build
	$(FUZZ_RUN) --seconds $(FUZZ_SECONDS) $(FUZZ_TARGETS)

# `make test` runs this; without clang (and libclang-rt-14-dev) it says so and passes.
fuzz-smoke:
	@if command -v $(FUZZ_CXX) >/dev/null 2>&1; then \
	    $(MAKE) --no-print-directory -f $(firstword $(MAKEFILE_LIST)) fuzz-build && \
	    $(FUZZ_RUN) --seconds $(FUZZ_SMOKE_SECONDS) --jobs $(FUZZ_JOBS) --smoke $(FUZZ_TARGETS); \
	else \
	    echo "fuzz-smoke: skipped, $(FUZZ_CXX) not installed (apt-get install clang-14 libclang-rt-14-dev)"; \
	fi

fuzz-clean:
	rm -rf $(FUZZ_BUILD)
