# Install rules: libraries, public headers, the version header and the CMake package.
#   idmatte_install_library(<target> EXPORT_NAME <name> [HEADERS <include-dir>])
# installs <target> as idmatte::<name> (shared: SONAME libX.so.MAJOR.MINOR, RPATH to its
# neighbours) and, with HEADERS, the *.h under <include-dir> to include/. Each library calls it
# where it is defined (src/lib, src/sampler, nodes); idmatte_install_package() at the end of the
# top-level CMakeLists.txt writes idmatteConfig.cmake for all of them.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(IDMATTE_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/idmatte CACHE STRING
    "Where `cmake --install` puts idmatteConfig.cmake (relative to the prefix)")

function(idmatte_install_library target)
    cmake_parse_arguments(ARG "" "EXPORT_NAME;HEADERS" "" ${ARGN})
    if(NOT ARG_EXPORT_NAME)
        message(FATAL_ERROR "idmatte_install_library(${target}): EXPORT_NAME is required")
    endif()
    if(NOT TARGET idmatte::${ARG_EXPORT_NAME})
        add_library(idmatte::${ARG_EXPORT_NAME} ALIAS ${target})
    endif()
    # 0.x: the ABI may change with every minor version, so the SONAME carries major.minor.
    # No -D<target>_EXPORTS (nothing reads it, symbols are exported by default): the shared
    # build and the wheel's static one then compile each source with the same command, and
    # ccache hands the wheel's build what build/ compiled (tests/python/test_package.py).
    set_target_properties(${target} PROPERTIES
        EXPORT_NAME ${ARG_EXPORT_NAME}
        VERSION ${PROJECT_VERSION}
        SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
        DEFINE_SYMBOL "")
    install(TARGETS ${target} EXPORT idmatteTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT runtime NAMELINK_COMPONENT devel
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT devel
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
    if(ARG_HEADERS)
        install(DIRECTORY ${ARG_HEADERS}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT devel
            FILES_MATCHING PATTERN "*.h")
    endif()
endfunction()

function(idmatte_install_package)
    # A host links the shared libraries. Static ones would have to carry their private
    # dependencies into the host's link (the fast decoder's build-tree OpenEXR among them), so a
    # static build (the Python wheel, the fuzz build) installs no CMake package.
    if(NOT BUILD_SHARED_LIBS)
        message(STATUS "idmatte: static libraries, no idmatteConfig.cmake is installed")
        return()
    endif()
    set(_dir ${PROJECT_BINARY_DIR}/cmake)
    configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/idmatteConfig.cmake.in
        ${_dir}/idmatteConfig.cmake INSTALL_DESTINATION ${IDMATTE_INSTALL_CMAKEDIR})
    # 0.x: a host asking for 0.2 gets any 0.2.z, never 0.3 (see SOVERSION above).
    write_basic_package_version_file(${_dir}/idmatteConfigVersion.cmake
        VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
    install(EXPORT idmatteTargets NAMESPACE idmatte:: DESTINATION ${IDMATTE_INSTALL_CMAKEDIR}
        COMPONENT devel)
    install(FILES ${_dir}/idmatteConfig.cmake ${_dir}/idmatteConfigVersion.cmake
        ${PROJECT_SOURCE_DIR}/cmake/idmatte_imported_fixes.cmake
        DESTINATION ${IDMATTE_INSTALL_CMAKEDIR} COMPONENT devel)
endfunction()
