# The host-application test (ctest entry host_example): install this build into a fresh prefix,
# build hosts against it with find_package(idmatte CONFIG) alone, and run them on the fixtures:
# - host_matte linked to idmatte::idmatte alone, on a machine view where nlohmann-json's config
#   is hidden (the core's package must not need it);
# - examples/host (COMPONENTS nodes), which must find nlohmann-json, and must fail to configure,
#   naming it, when it is hidden.
# Also checks that the installed command and Python module run from the prefix.
#   cmake -DBUILD=<build dir> -DSOURCE=<repo> -DFIXTURES=<dir> -DPYTHON=<python3>
#         [-DLAUNCHER=ccache] [-DSANITIZE=ON] -P tests/host_example.cmake
if(NOT PYTHON)
    find_program(PYTHON python3 REQUIRED)
endif()
foreach(_v BUILD SOURCE FIXTURES)
    if(NOT ${_v})
        message(FATAL_ERROR "host_example.cmake: -D${_v}= is required")
    endif()
endforeach()
set(PREFIX ${BUILD}/host-prefix)
set(HOST_BUILD ${BUILD}/host-build)
set(CORE_HOST ${BUILD}/host-core)
set(NOJSON_BUILD ${BUILD}/host-build-nojson)

function(run)
    execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                    TIMEOUT 900)
    string(JOIN " " cmd ${ARGN})
    if(NOT rc EQUAL 0)
        message(FATAL_ERROR "FAILED (${rc}): ${cmd}\n${out}\n${err}")
    endif()
    message(STATUS "ok: ${cmd}\n${out}")
    set(run_out "${out}${err}" PARENT_SCOPE)
endfunction()

# A fresh prefix and a fresh host build, every time.
file(REMOVE_RECURSE ${PREFIX} ${HOST_BUILD} ${CORE_HOST} ${NOJSON_BUILD})
run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${PREFIX})
foreach(_f include/idmatte/idmatte.h include/idmatte/version.h include/idmatte/sampler.h
        include/idmatte/nodes.h include/idmatte/nodes/graph.h
        lib/cmake/idmatte/idmatteConfig.cmake lib/cmake/idmatte/idmatteConfigVersion.cmake)
    if(NOT EXISTS ${PREFIX}/${_f})
        message(FATAL_ERROR "not installed: ${PREFIX}/${_f}")
    endif()
endforeach()

# Only the prefix: no package registry, no system idmatte, nothing from the source tree.
set(_configure ${CMAKE_COMMAND} -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${PREFIX}
    -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
if(LAUNCHER)
    list(APPEND _configure -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
# A program linked to a sanitized libidmatte must load the sanitizer runtime first, so the host
# is built with the same flags (else the runtime arrives with the library, after other
# libraries' constructors ran uninstrumented, and the program crashes before main).
if(SANITIZE)
    list(APPEND _configure "-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined -fno-omit-frame-pointer"
         "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined")
endif()
set(_hide_json -DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON)

# The core alone: its package must configure without nlohmann-json.
set(CORE_SOURCE ${CORE_HOST}/src)
set(CORE_BUILD ${CORE_HOST}/build)
file(WRITE ${CORE_SOURCE}/CMakeLists.txt "cmake_minimum_required(VERSION 3.20)
project(idmatte_core_host LANGUAGES CXX)
find_package(idmatte 0.2 CONFIG REQUIRED)
message(STATUS \"idmatte \${idmatte_VERSION} from \${idmatte_DIR}\")
add_executable(host_matte ${SOURCE}/examples/host/host_matte.cpp)
target_compile_features(host_matte PRIVATE cxx_std_17)
target_link_libraries(host_matte PRIVATE idmatte::idmatte)\n")
run(${_configure} -S ${CORE_SOURCE} -B ${CORE_BUILD} ${_hide_json})
if(NOT run_out MATCHES "idmatte [0-9.]+ from ${PREFIX}/lib/cmake/idmatte")
    message(FATAL_ERROR "the core host did not find idmatte in ${PREFIX}:\n${run_out}")
endif()
run(${CMAKE_COMMAND} --build ${CORE_BUILD} -j 2)

# The nodes: examples/host asks for COMPONENTS nodes, which needs nlohmann-json: refused, and
# named, when it is hidden...
execute_process(COMMAND ${_configure} -S ${SOURCE}/examples/host -B ${NOJSON_BUILD}
    ${_hide_json} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
if(rc EQUAL 0 OR NOT "${out}${err}" MATCHES "nlohmann_json")
    message(FATAL_ERROR "COMPONENTS nodes configured without nlohmann-json (${rc}):\n${out}\n${err}")
endif()
# ... and found when it is there (host_matte is built above, against the core alone).
run(${_configure} -S ${SOURCE}/examples/host -B ${HOST_BUILD})
if(NOT run_out MATCHES "idmatte [0-9.]+ from ${PREFIX}/lib/cmake/idmatte")
    message(FATAL_ERROR "examples/host did not find idmatte in ${PREFIX}:\n${run_out}")
endif()
run(${CMAKE_COMMAND} --build ${HOST_BUILD} -j 2 --target host_graph)

# The program links the installed shared library, not the build tree's.
set(_exe ${CORE_BUILD}/host_matte)
find_program(_ldd ldd)
if(_ldd)
    run(${_ldd} ${_exe})
    if(run_out MATCHES "libidmatte[^ ]* => ([^ ]+)")
        if(NOT CMAKE_MATCH_1 MATCHES "^${PREFIX}/")
            message(FATAL_ERROR "host_matte loads ${CMAKE_MATCH_1}, not the one in ${PREFIX}")
        endif()
    endif()
endif()

# The same mattes from the file, from an ImageBuf, and into a buffer over a ROI: scanline and
# tiled files, a sidecar manifest, a wildcard, names with commas and quotes.
set(P ${FIXTURES}/psyop)
run(${_exe} ${P}/cornellBox_CryptoWildcard.0001.exr uCryptoWildcard "rect_*, sphere_?_2")
run(${_exe} ${P}/multichannel.exr crypto_object "*")
run(${_exe} ${P}/sidecar_manifest.exr crypto_asset "*")
run(${_exe} ${P}/special_chars.exr special_chars "\"name, with, comma\", *")

# The nodes: a graph file over a fixture, evaluated by the installed idmatte::nodes.
file(WRITE ${HOST_BUILD}/comp.json "{\"version\": 1, \"nodes\": [
  {\"name\": \"src\", \"type\": \"CryptoSource\",
   \"params\": {\"file\": \"${P}/multichannel.exr\", \"layer\": \"crypto_object\"}},
  {\"name\": \"key\", \"type\": \"Keyer\", \"inputs\": {\"source\": \"src\"},
   \"params\": {\"matte_list\": \"*\"}},
  {\"name\": \"grade\", \"type\": \"MatteGrade\", \"inputs\": {\"image\": \"src\", \"matte\": \"key\"},
   \"params\": {\"transform\": {\"type\": \"cdl\", \"slope\": [1.2, 1.0, 0.8]}}}],
  \"output\": \"grade\"}\n")
run(${HOST_BUILD}/host_graph ${HOST_BUILD}/comp.json key)

# The installed command and Python module run from the prefix, without LD_LIBRARY_PATH.
if(EXISTS ${PREFIX}/bin/idmatte)
    run(${PREFIX}/bin/idmatte --version)
endif()
file(GLOB _site LIST_DIRECTORIES true ${PREFIX}/lib/python*/site-packages)
if(_site)
    file(WRITE ${HOST_BUILD}/import_check.py
        "import idmatte\n"
        "assert idmatte.__file__.startswith('${PREFIX}/'), idmatte.__file__\n"
        "assert idmatte.id_hex('bunny') == '13851a76'\n"
        "print('idmatte', idmatte.__version__, 'from', idmatte.__file__)\n")
    set(_preload)
    if(SANITIZE)
        # The interpreter is not instrumented: the sanitizer runtimes must be preloaded (as
        # `make sanitize` does for the Python suites), and CPython's exit is not leak-clean.
        foreach(_rt libasan.so libubsan.so)
            execute_process(COMMAND c++ -print-file-name=${_rt} OUTPUT_VARIABLE _path
                            OUTPUT_STRIP_TRAILING_WHITESPACE)
            list(APPEND _preload ${_path})
        endforeach()
        list(JOIN _preload " " _preload)
        set(_preload "LD_PRELOAD=${_preload}" "ASAN_OPTIONS=detect_leaks=0")
    endif()
    run(${CMAKE_COMMAND} -E env PYTHONPATH=${_site} --unset=LD_LIBRARY_PATH ${_preload}
        ${PYTHON} ${HOST_BUILD}/import_check.py)
endif()
