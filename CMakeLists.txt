# idmatte: ranked ID-coverage (Cryptomatte) EXR toolkit over OpenImageIO, OpenEXR, OpenColorIO.
cmake_minimum_required(VERSION 3.20)
project(idmatte VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(IDMATTE_BUILD_CLI "Build the idmatte command" ON)
option(IDMATTE_BUILD_PYTHON "Build the Python bindings" ON)
option(IDMATTE_BUILD_TESTS "Build the unit tests" ON)
option(IDMATTE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(IDMATTE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)

if(IDMATTE_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(idmatte_deps)

# The core: may depend on OpenImageIO, OpenEXR, nlohmann-json. Nothing else.
add_subdirectory(src/lib)
# The reference sampler: depends on the core.
add_subdirectory(src/sampler)
# The command: depends on the core (and OpenColorIO for display transforms).
if(IDMATTE_BUILD_CLI)
    add_subdirectory(src/cli)
endif()
# The bindings: depend on the core and pybind11 only.
if(IDMATTE_BUILD_PYTHON)
    add_subdirectory(python)
endif()
if(IDMATTE_BUILD_TESTS)
    enable_testing()
    # The README's C++ examples: depend on the public headers only.
    add_subdirectory(examples/cpp)
    add_subdirectory(tests)
endif()
# The fuzz targets: depend on the core only (clang, ASan + UBSan + libFuzzer).
if(IDMATTE_FUZZ)
    add_subdirectory(tests/fuzz)
endif()
