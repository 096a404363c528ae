# Tests. Unit tests (gtest) link the core only; the CLI and Python suites run the built artefacts.
find_package(GTest REQUIRED)
include(GoogleTest)

file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/test_tmp)
# The real-world sample files are in the repository (tests/data); $IDMATTE_FIXTURES may point
# the tests at another copy.
set(IDMATTE_FIXTURES "$ENV{IDMATTE_FIXTURES}")
if(NOT IDMATTE_FIXTURES)
    set(IDMATTE_FIXTURES "${CMAKE_CURRENT_SOURCE_DIR}/data")
endif()

# idmatte_add_unit_test(<name> <sources...>): one gtest binary, each TEST its own ctest entry.
function(idmatte_add_unit_test name)
    add_executable(${name} ${ARGN})
    target_link_libraries(${name} PRIVATE idmatte idmatte_sampler GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
    target_compile_definitions(${name} PRIVATE
        IDMATTE_FIXTURES_DEFAULT="${IDMATTE_FIXTURES}"
        IDMATTE_TEST_TMP="${PROJECT_BINARY_DIR}/test_tmp"
        IDMATTE_TEST_SUPPORT="${PROJECT_SOURCE_DIR}/tests/support")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

add_subdirectory(unit)


# A host application built outside the tree against `cmake --install` of this build
# (examples/host, find_package(idmatte CONFIG) alone).
add_test(NAME host_example COMMAND ${CMAKE_COMMAND}
    -DBUILD=${PROJECT_BINARY_DIR} -DSOURCE=${PROJECT_SOURCE_DIR} -DFIXTURES=${IDMATTE_FIXTURES}
    -DPYTHON=${Python_EXECUTABLE} -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
    -DSANITIZE=${IDMATTE_SANITIZE}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/host_example.cmake)
set_tests_properties(host_example PROPERTIES TIMEOUT 900)
