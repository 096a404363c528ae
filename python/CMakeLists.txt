# The Python bindings: the pybind11 extension `idmatte._idmatte` plus the pure-Python package
# around it. Depends on the core and pybind11 only (numpy and OpenImageIO's Python module are
# used at run time by the pure-Python layer, never at build time).
#
# The package is assembled in ${PROJECT_BINARY_DIR}/python/idmatte so that
#   PYTHONPATH=build/python /usr/bin/python3 -c "import idmatte"
# works straight from the build tree; `pip install .` (scikit-build-core, see pyproject.toml)
# installs the same files through the install rules at the bottom.

find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

set(IDMATTE_PY_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/idmatte)

pybind11_add_module(idmatte_python MODULE
    py_module.cpp
    py_common.cpp
    py_cache.cpp
    py_hash.cpp
    py_list.cpp
    py_selection.cpp
    py_layer.cpp
    py_file.cpp
    py_manifest.cpp
    py_decrypt.cpp
    py_io.cpp
    py_picture.cpp
    py_render.cpp
    py_nodes.cpp
    py_sequence.cpp
    py_author.cpp
)
target_link_libraries(idmatte_python PRIVATE idmatte idmatte_nodes idmatte_sampler)
target_compile_options(idmatte_python PRIVATE -Wall -Wextra)
set_target_properties(idmatte_python PROPERTIES
    OUTPUT_NAME _idmatte
    LIBRARY_OUTPUT_DIRECTORY ${IDMATTE_PY_PACKAGE_DIR}
    # Multi-config generators would otherwise add a per-config subfolder.
    LIBRARY_OUTPUT_DIRECTORY_RELEASE ${IDMATTE_PY_PACKAGE_DIR}
    LIBRARY_OUTPUT_DIRECTORY_DEBUG ${IDMATTE_PY_PACKAGE_DIR})

# The pure-Python part of the package, copied next to the extension on every build (a changed
# .py is picked up by the next `cmake --build` without reconfiguring).
file(GLOB IDMATTE_PY_FILES CONFIGURE_DEPENDS
    ${CMAKE_CURRENT_SOURCE_DIR}/idmatte/*.py
    ${CMAKE_CURRENT_SOURCE_DIR}/idmatte/*.pyi
    ${CMAKE_CURRENT_SOURCE_DIR}/idmatte/py.typed)
set(IDMATTE_PY_COPIES)
foreach(_src ${IDMATTE_PY_FILES})
    get_filename_component(_name ${_src} NAME)
    set(_dst ${IDMATTE_PY_PACKAGE_DIR}/${_name})
    add_custom_command(OUTPUT ${_dst}
        COMMAND ${CMAKE_COMMAND} -E copy_if_different ${_src} ${_dst}
        DEPENDS ${_src}
        COMMENT "Copying python/idmatte/${_name}")
    list(APPEND IDMATTE_PY_COPIES ${_dst})
endforeach()
# The browser viewer (idmatte.view): a subpackage with its page (static/), copied the same way.
file(GLOB_RECURSE IDMATTE_VIEW_FILES CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
    ${CMAKE_CURRENT_SOURCE_DIR}/idmatte/view/*.py
    ${CMAKE_CURRENT_SOURCE_DIR}/idmatte/view/static/*)
foreach(_rel ${IDMATTE_VIEW_FILES})
    set(_dst ${PROJECT_BINARY_DIR}/python/${_rel})
    add_custom_command(OUTPUT ${_dst}
        COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/${_rel} ${_dst}
        DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${_rel}
        COMMENT "Copying python/${_rel}")
    list(APPEND IDMATTE_PY_COPIES ${_dst})
endforeach()
add_custom_target(idmatte_python_files ALL DEPENDS ${IDMATTE_PY_COPIES})
add_dependencies(idmatte_python idmatte_python_files)

# Install: into the wheel's root when scikit-build-core drives the build, else into the
# interpreter's site-packages layout under CMAKE_INSTALL_PREFIX.
if(SKBUILD)
    set(_py_dest idmatte)
else()
    set(_py_dest
        lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages/idmatte)
endif()
set(IDMATTE_PYTHON_INSTALL_DIR ${_py_dest} CACHE STRING
    "Where `cmake --install` puts the idmatte Python package (relative to the prefix)")
# Installed beside shared idmatte libraries, the module finds them from its own folder.
file(RELATIVE_PATH _py_to_lib ${CMAKE_INSTALL_PREFIX}/${IDMATTE_PYTHON_INSTALL_DIR}
    ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR})
set_target_properties(idmatte_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_py_to_lib}")
install(TARGETS idmatte_python
    LIBRARY DESTINATION ${IDMATTE_PYTHON_INSTALL_DIR} COMPONENT python)
install(FILES ${IDMATTE_PY_FILES}
    DESTINATION ${IDMATTE_PYTHON_INSTALL_DIR} COMPONENT python)
install(DIRECTORY idmatte/view DESTINATION ${IDMATTE_PYTHON_INSTALL_DIR} COMPONENT python
    FILES_MATCHING PATTERN "*.py" PATTERN "*.html" PATTERN "*.js" PATTERN "*.css"
    PATTERN "__pycache__" EXCLUDE)
# `idmatte view` runs this interpreter on this package (build tree first, then the prefix).
if(TARGET idmatte_cli)
    target_compile_definitions(idmatte_cli PRIVATE
        IDMATTE_PYTHON="${Python_EXECUTABLE}"
        IDMATTE_PYTHON_INSTALL_DIR="${IDMATTE_PYTHON_INSTALL_DIR}")
endif()
# The shipped OCIO config beside the extension, where default_ocio_config() looks first (a
# wheel has no share/ folder).
install(FILES ${PROJECT_SOURCE_DIR}/src/ocio/config.ocio
    DESTINATION ${IDMATTE_PYTHON_INSTALL_DIR}/ocio COMPONENT python)
