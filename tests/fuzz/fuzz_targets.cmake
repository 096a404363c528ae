# The fuzz targets, included by tests/fuzz/CMakeLists.txt.
set(IDMATTE_FUZZ_DIR ${CMAKE_CURRENT_LIST_DIR})
get_filename_component(IDMATTE_FUZZ_ROOT ${CMAKE_CURRENT_LIST_DIR}/../.. ABSOLUTE)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "IDMATTE_FUZZ needs clang: configure with CC=clang CXX=clang++")
endif()

set(_idmatte_fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
# The core library: coverage feedback for libFuzzer plus ASan/UBSan.
target_compile_options(idmatte PRIVATE -fsanitize=fuzzer-no-link ${_idmatte_fuzz_sanitizers})

# `cmake --build <dir> --target idmatte_fuzzers` builds the targets and what they link, nothing
# else (not the nodes, which no target feeds).
add_custom_target(idmatte_fuzzers)

# idmatte_add_fuzzer(<name>): tests/fuzz/<name>.cpp with LLVMFuzzerTestOneInput -> bin/<name>.
function(idmatte_add_fuzzer name)
    add_executable(${name} ${IDMATTE_FUZZ_DIR}/${name}.cpp ${ARGN})
    target_link_libraries(${name} PRIVATE idmatte)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${_idmatte_fuzz_sanitizers})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer ${_idmatte_fuzz_sanitizers})
    set_target_properties(${name} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
    add_dependencies(idmatte_fuzzers ${name})
endfunction()

idmatte_add_fuzzer(fuzz_matte_list)
idmatte_add_fuzzer(fuzz_match_entry)
idmatte_add_fuzzer(fuzz_manifest)
idmatte_add_fuzzer(fuzz_header)

# The scene parser belongs to the sampler library, instrumented the same way.
target_compile_options(idmatte_sampler PRIVATE -fsanitize=fuzzer-no-link ${_idmatte_fuzz_sanitizers})
idmatte_add_fuzzer(fuzz_scene)
target_link_libraries(fuzz_scene PRIVATE idmatte_sampler)
