# libFuzzer targets over the core (issue 6). Depends on the core library only.
# Built only with IDMATTE_FUZZ=ON, with clang, in a build directory of its own (mk/fuzz.mk uses
# build-fuzz): the library is instrumented with -fsanitize=fuzzer-no-link,address,undefined and
# each target links -fsanitize=fuzzer. The corpus is generated at run time (make_seeds.py), never
# stored in the repository; only crash reproducers live here, in regressions/<target>/.
include(${CMAKE_CURRENT_LIST_DIR}/fuzz_targets.cmake)
