# The fast rank decoder's OpenEXR (issue 11): OpenEXR 3.3 with libdeflate, built from the
# `openexr` source distribution on PyPI, as static libraries private to idmatte.
#
# Why: Debian's OpenEXR 3.1 inflates ZIP blocks with zlib; 3.3 uses libdeflate, which decodes
# the rank channels about twice as fast (README.md, Benchmarks, has the measured floors). OpenImageIO
# keeps using Debian's shared OpenEXR 3.1 for everything else.
#
# Two copies of OpenEXR in one process must not see each other:
# - the C++ API of each lives in its own versioned namespaces (Imf_3_1 / Imf_3_3, Iex_3_x,
#   IlmThread_3_x), so the C++ symbols differ;
# - OpenEXRCore's C functions (exr_*) have the same names in both: the static copy is compiled
#   with hidden visibility (OPENEXR_USE_DEFAULT_VISIBILITY turns OpenEXR's export attributes
#   off, the visibility presets hide the rest) and every link drops its symbols from the
#   dynamic symbol table (--exclude-libs), so the Python module and the CLI bind their calls
#   to the static copy at link time and OpenImageIO's calls stay with libOpenEXRCore-3_1.so.
# Imath (Debian's 3.1, a shared library) is the one both copies share: its ABI is the same.
#
# IDMATTE_FAST_EXR=OFF builds the rank decoder against Debian's OpenEXR instead (no download).
# IDMATTE_FAST_EXR_PREFIX=<dir> links the OpenEXR another idmatte build already installed (its
# _deps/openexr-<version>) instead of downloading and compiling it again: the fuzz build
# (mk/fuzz.mk) links build/'s. It is compiled plainly either way (it is not idmatte's code).
#
# Defines two INTERFACE targets:
#   idmatte::fast_openexr_headers  the include path: ONLY for the rank decoder's translation unit
#                                  (src/lib/layer/rank_decode.cpp, which includes no header that
#                                  pulls in Debian's OpenEXR), never for the rest of idmatte;
#   idmatte::fast_openexr          the static libraries and the link options, for whatever links
#                                  the decoder's object code (idmatte, and so its users).

option(IDMATTE_FAST_EXR "Decode ranks with a private static OpenEXR 3.3 + libdeflate (downloaded from PyPI)" ON)

set(IDMATTE_FAST_EXR_VERSION 3.3.17)
set(IDMATTE_FAST_EXR_URL
    "https://files.pythonhosted.org/packages/35/a3/2502d24f91b94ca2b6f29d2d6829d041874c901fde90e65d1a3b4da87cec/openexr-3.3.17.tar.gz")
set(IDMATTE_FAST_EXR_SHA256 54e8f11497324f0b3533c545235965d1a30586cecb32414d24ee8790cad7d6ef)
# A copy of the source distribution already on disk (an offline machine) is used instead.
set(IDMATTE_FAST_EXR_TARBALL "" CACHE FILEPATH "Local openexr-${IDMATTE_FAST_EXR_VERSION}.tar.gz (default: download from PyPI)")

if(NOT IDMATTE_FAST_EXR)
    unset(IDMATTE_FAST_EXR_INSTALL_DIR CACHE)
    add_library(idmatte_fast_openexr_headers INTERFACE)
    target_link_libraries(idmatte_fast_openexr_headers INTERFACE OpenEXR::OpenEXR)
    target_compile_definitions(idmatte_fast_openexr_headers INTERFACE IDMATTE_FAST_EXR=0)
    add_library(idmatte_fast_openexr INTERFACE)
    target_link_libraries(idmatte_fast_openexr INTERFACE OpenEXR::OpenEXR)
    add_library(idmatte::fast_openexr_headers ALIAS idmatte_fast_openexr_headers)
    add_library(idmatte::fast_openexr ALIAS idmatte_fast_openexr)
    return()
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
find_package(Imath CONFIG REQUIRED)
include(ExternalProject)

set(IDMATTE_FAST_EXR_PREFIX "" CACHE PATH
    "OpenEXR ${IDMATTE_FAST_EXR_VERSION} installed by another idmatte build (default: build one)")
if(IDMATTE_FAST_EXR_PREFIX)
    set(_exr_prefix ${IDMATTE_FAST_EXR_PREFIX})
else()
    set(_exr_prefix ${PROJECT_BINARY_DIR}/_deps/openexr-${IDMATTE_FAST_EXR_VERSION})
endif()
# The Makefile reads it, to let the fuzz and sanitizer builds link this one's libraries.
set(IDMATTE_FAST_EXR_INSTALL_DIR ${_exr_prefix} CACHE INTERNAL "Where the private OpenEXR is")
set(_exr_suffix 3_3)
set(_exr_libs OpenEXR OpenEXRCore IlmThread Iex)
set(_exr_byproducts)
foreach(_l ${_exr_libs})
    list(APPEND _exr_byproducts ${_exr_prefix}/lib/lib${_l}-${_exr_suffix}.a)
endforeach()

if(IDMATTE_FAST_EXR_PREFIX)
    # The libraries must be there now, and be the version this code was written against.
    set(_exr_config ${_exr_prefix}/include/OpenEXR/OpenEXRConfig.h)
    set(_exr_found)
    if(EXISTS ${_exr_config})
        file(STRINGS ${_exr_config} _exr_found REGEX "define OPENEXR_VERSION_STRING")
    endif()
    foreach(_lib ${_exr_byproducts})
        if(NOT EXISTS ${_lib})
            set(_exr_found)
        endif()
    endforeach()
    if(NOT _exr_found MATCHES "\"${IDMATTE_FAST_EXR_VERSION}\"")
        message(FATAL_ERROR "IDMATTE_FAST_EXR_PREFIX=${_exr_prefix} holds no OpenEXR "
            "${IDMATTE_FAST_EXR_VERSION} (lib/libOpenEXR-${_exr_suffix}.a, "
            "include/OpenEXR/OpenEXRConfig.h): build that tree's openexr_fast target first")
    endif()
    message(STATUS "idmatte: the rank decoder links ${_exr_prefix}")
    # Nothing to build: the name stays, for what depends on it (and `--target openexr_fast`).
    add_custom_target(openexr_fast)
else()
    if(IDMATTE_FAST_EXR_TARBALL)
        set(_exr_url ${IDMATTE_FAST_EXR_TARBALL})
    else()
        set(_exr_url ${IDMATTE_FAST_EXR_URL})
    endif()
    # The sanitizer build links it too: it is compiled plainly (it is not idmatte's code), but
    # with the same compiler.
    set(_exr_launcher)
    if(CMAKE_CXX_COMPILER_LAUNCHER)
        set(_exr_launcher -DCMAKE_C_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
                          -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
    endif()

    # OpenEXRCore undoes ZIP's byte predictor with SSE4.1 when it is compiled for it, else one
    # byte at a time: on a file of several layers that scalar loop was 42% of a batch's CPU
    # (perf), more than the inflate itself. x86-64's baseline has no SSE4.1, so ask for it when
    # this machine has it (the library is built here, for here).
    set(_exr_simd)
    if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND EXISTS /proc/cpuinfo)
        file(STRINGS /proc/cpuinfo _exr_flags REGEX "^flags" LIMIT_COUNT 1)
        if(_exr_flags MATCHES " sse4_1( |$)")
            set(_exr_simd -DCMAKE_C_FLAGS=-msse4.1 -DCMAKE_CXX_FLAGS=-msse4.1)
        endif()
    endif()
    option(IDMATTE_FAST_EXR_SSE41 "Build the private OpenEXR with SSE4.1 when this CPU has it" ON)
    if(NOT IDMATTE_FAST_EXR_SSE41)
        set(_exr_simd)
    endif()

    ExternalProject_Add(openexr_fast
        URL ${_exr_url}
        URL_HASH SHA256=${IDMATTE_FAST_EXR_SHA256}
        DOWNLOAD_NO_PROGRESS ON
        DOWNLOAD_EXTRACT_TIMESTAMP ON
        # Only the libraries the decoder links: OpenEXRUtil (image containers, file checks) is
        # not needed, and tools, tests and examples are off below.
        PATCH_COMMAND sed -i "/add_subdirectory( *OpenEXRUtil *)/d" <SOURCE_DIR>/src/lib/CMakeLists.txt
        PREFIX ${PROJECT_BINARY_DIR}/_deps/openexr-build
        INSTALL_DIR ${_exr_prefix}
        CMAKE_ARGS
            -DCMAKE_BUILD_TYPE=Release
            -DCMAKE_INSTALL_PREFIX=<INSTALL_DIR>
            -DCMAKE_INSTALL_LIBDIR=lib
            -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
            ${_exr_launcher}
            ${_exr_simd}
            -DBUILD_SHARED_LIBS=OFF
            -DBUILD_TESTING=OFF
            -DOPENEXR_BUILD_TOOLS=OFF
            -DOPENEXR_INSTALL_TOOLS=OFF
            -DOPENEXR_BUILD_EXAMPLES=OFF
            -DOPENEXR_BUILD_PYTHON=OFF
            -DOPENEXR_INSTALL_PKG_CONFIG=OFF
            -DOPENEXR_FORCE_INTERNAL_DEFLATE=OFF
            -DOPENEXR_FORCE_INTERNAL_IMATH=OFF
            -DOPENEXR_USE_DEFAULT_VISIBILITY=ON
            -DCMAKE_C_VISIBILITY_PRESET=hidden
            -DCMAKE_CXX_VISIBILITY_PRESET=hidden
            -DCMAKE_VISIBILITY_INLINES_HIDDEN=ON
            -DCMAKE_POSITION_INDEPENDENT_CODE=ON
        BUILD_BYPRODUCTS ${_exr_byproducts}
        # Built only when something links it (the rank decoder, the bench floor).
        EXCLUDE_FROM_ALL TRUE
    )
endif()

file(MAKE_DIRECTORY ${_exr_prefix}/include/OpenEXR)
add_library(idmatte_fast_openexr_headers INTERFACE)
add_dependencies(idmatte_fast_openexr_headers openexr_fast)
# -I (not -isystem): searched before the -isystem /usr/include/OpenEXR that OpenImageIO's target
# brings, so the translation unit sees 3.3's headers only, as <OpenEXR/ImfX.h> or <ImfX.h>.
target_include_directories(idmatte_fast_openexr_headers INTERFACE
    ${_exr_prefix}/include ${_exr_prefix}/include/OpenEXR)
# Imath's headers only: linking Imath here would put it before the static libraries that need it.
target_include_directories(idmatte_fast_openexr_headers INTERFACE
    $<TARGET_PROPERTY:Imath::Imath,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(idmatte_fast_openexr_headers INTERFACE IDMATTE_FAST_EXR=1)

add_library(idmatte_fast_openexr INTERFACE)
add_dependencies(idmatte_fast_openexr openexr_fast)
set(_exclude)
foreach(_lib ${_exr_byproducts})
    target_link_libraries(idmatte_fast_openexr INTERFACE ${_lib})
    get_filename_component(_name ${_lib} NAME)
    list(APPEND _exclude ${_name})
endforeach()
string(REPLACE ";" ":" _exclude "${_exclude}")
target_link_libraries(idmatte_fast_openexr INTERFACE Imath::Imath PkgConfig::LIBDEFLATE Threads::Threads)
target_link_options(idmatte_fast_openexr INTERFACE "LINKER:--exclude-libs,${_exclude}")
add_library(idmatte::fast_openexr_headers ALIAS idmatte_fast_openexr_headers)
add_library(idmatte::fast_openexr ALIAS idmatte_fast_openexr)
