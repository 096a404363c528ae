# idmatte: ranked ID-coverage (Cryptomatte) EXR toolkit over OpenImageIO, OpenEXR, OpenColorIO.
cmake_minimum_required(VERSION 3.20)
project(idmatte VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

# Shared libraries are what a host application links (`find_package(idmatte CONFIG)`); the
# Python wheel (pyproject.toml) builds static ones so the extension module stands alone.
option(BUILD_SHARED_LIBS "Build the idmatte libraries as shared libraries" ON)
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
include(idmatte_install)
# Installed binaries and libraries find their neighbours in <prefix>/lib (bin/../lib, lib/../lib).
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
include(idmatte_fast_exr)

# The core: may depend on OpenImageIO, OpenEXR, nlohmann-json. Nothing else.
add_subdirectory(src/lib)
# The reference sampler: depends on the core.
add_subdirectory(src/sampler)
# The compositing nodes: depend on the core and OpenColorIO.
add_subdirectory(nodes)
# The command: argument handling over the core and the nodes.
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
# The benchmark's floor programs (bench/run_bench.py, run by `make bench`; not in the wheel).
if(IDMATTE_BUILD_TESTS AND IDMATTE_BUILD_CLI)
    add_subdirectory(bench)
endif()
# The fuzz targets: depend on the core only (clang, ASan + UBSan + libFuzzer).
if(IDMATTE_FUZZ)
    add_subdirectory(tests/fuzz)
endif()
# idmatteConfig.cmake for every library installed above (cmake/idmatte_install.cmake).
idmatte_install_package()
