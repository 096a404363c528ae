# Sanitizers (issue 6). Included from the top-level Makefile:
#   make sanitize   build everything with ASan + UBSan (IDMATTE_SANITIZE=ON) into build-sanitize/
#                   and run ctest, then the CLI-driven pytest suites, then the Python suite.
#                   The private OpenEXR is linked from $(BUILD), which is configured for it.
# The Python extension is loaded into an uninstrumented /usr/bin/python3, so ASan's runtime must
# come first: the Python suites run with LD_PRELOAD=libasan (and libubsan) of the compiler that
# built the extension, and with leak detection off (CPython keeps its objects alive at exit by
# design; leaks are checked by ctest and the CLI runs instead).
SANITIZE_BUILD ?= build-sanitize
SANITIZE_JOBS  ?= $(shell nproc)
SANITIZE_CXX   ?= $(shell command -v c++)
SAN_ASAN_OPTIONS  := allocator_may_return_null=1:abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1
SAN_UBSAN_OPTIONS := print_stacktrace=1:halt_on_error=1
SAN_LIBS = $(shell $(SANITIZE_CXX) -print-file-name=libasan.so) $(shell $(SANITIZE_CXX) -print-file-name=libubsan.so)

.PHONY: sanitize sanitize-build

# The private OpenEXR is $(BUILD)'s (Makefile, SHARED_EXR_ARGS): compiled plainly, as ever.
$(SANITIZE_BUILD)/CMakeCache.txt: | deps shared-exr
	CXX=$(SANITIZE_CXX) cmake -S . -B $(SANITIZE_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	    -DIDMATTE_SANITIZE=ON -DPython_EXECUTABLE=$(PYTHON) $(SHARED_EXR_ARGS) $(CCACHE_ARGS)

sanitize-build: shared-exr $(SANITIZE_BUILD)/CMakeCache.txt
	cmake --build $(SANITIZE_BUILD) -j $(SANITIZE_JOBS)

# All three suites run even when one fails; the target fails if any did.
sanitize: sanitize-build
	@status=0; \
	echo "== sanitize: ctest"; \
	( cd $(SANITIZE_BUILD) && ASAN_OPTIONS=$(SAN_ASAN_OPTIONS) UBSAN_OPTIONS=$(SAN_UBSAN_OPTIONS) \
	    ctest --output-on-failure -j $(SANITIZE_JOBS) --timeout 1200 ) || status=1; \
	echo "== sanitize: CLI suites (instrumented idmatte, leaks checked; mk/sanitized_pytest.py)"; \
	LD_PRELOAD="$(SAN_LIBS)" ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
	    IDMATTE_CHILD_ASAN_OPTIONS=$(SAN_ASAN_OPTIONS) UBSAN_OPTIONS=$(SAN_UBSAN_OPTIONS) \
	    IDMATTE_SANITIZED=1 PYTHONPATH=$(abspath $(SANITIZE_BUILD))/python \
	    IDMATTE_BUILD=$(abspath $(SANITIZE_BUILD)) \
	    $(PYTHON) mk/sanitized_pytest.py -q -p no:cacheprovider tests/cli tests/reliability \
	    || status=1; \
	echo "== sanitize: Python suite (sanitizer runtimes preloaded, leak checks off)"; \
	LD_PRELOAD="$(SAN_LIBS)" ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
	    UBSAN_OPTIONS=$(SAN_UBSAN_OPTIONS) IDMATTE_SANITIZED=1 \
	    PYTHONPATH=$(abspath $(SANITIZE_BUILD))/python IDMATTE_BUILD=$(abspath $(SANITIZE_BUILD)) \
	    $(PYTHON) -m pytest -q -p no:cacheprovider $(wildcard tests/python) || status=1; \
	exit $$status
