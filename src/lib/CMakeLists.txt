# The core library. Depends on OpenImageIO, OpenEXR and nlohmann-json only; never on the sampler.
# Its folders are the stages a request goes through:
#   file -> layer -> selection -> kernels -> ops
add_library(idmatte
    # file: headers, layer discovery, the one way files are opened
    file/discovery.cpp
    file/exr_input.cpp
    file/file.cpp
    file/identity.cpp
    # layer: one layer's manifest and its decoded ranks, the shared cache
    layer/cache.cpp
    layer/layer.cpp
    layer/manifest.cpp
    layer/name_tree.cpp
    layer/rank_image.cpp
    # selection: names -> ids (hashes, the list grammar, wildcard patterns)
    selection/hash.cpp
    selection/list_check.cpp
    selection/matte_list.cpp
    selection/name_search.cpp
    selection/pattern.cpp
    selection/selection.cpp
    selection/suggest.cpp
    # kernels: pixel loops over decoded ranks (integer compares only)
    kernels/matte.cpp
    kernels/rank_index.cpp
    kernels/keyable.cpp
    kernels/pick.cpp
    kernels/decrypt.cpp
    kernels/validate.cpp
    # ops: what every front end does with results (the beauty, colour, writing files and
    # their headers, the file description)
    ops/beauty.cpp
    ops/color.cpp
    ops/info.cpp
    ops/metadata.cpp
    ops/output.cpp
    ops/file_names.cpp
    ops/decrypt_image.cpp
    ops/picture.cpp
    ops/write.cpp
    ops/sequence.cpp
    # author: layers made in comp (merge, encrypt) and written together (pack)
    author/authored_layer.cpp
    author/encrypt.cpp
    author/merge.cpp
    author/write_layers.cpp
    version.cpp
)
# The generated headers (version.h) sit beside the source ones in the build tree and are
# installed with them.
configure_file(${PROJECT_SOURCE_DIR}/src/include/idmatte/version.h.in
    ${PROJECT_BINARY_DIR}/include/idmatte/version.h @ONLY)
target_include_directories(idmatte PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src/include>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>)
target_link_libraries(idmatte
    PUBLIC OpenImageIO::OpenImageIO OpenEXR::OpenEXR
    PRIVATE nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
# The rank decoder is compiled apart, against the OpenEXR of cmake/idmatte_fast_exr.cmake (a
# private static OpenEXR 3.3 with libdeflate, or Debian's with IDMATTE_FAST_EXR=OFF): only this
# translation unit sees those headers; the rest of the core sees Debian's OpenEXR, as
# OpenImageIO does. Its object code goes into idmatte, which links the static libraries
# privately (their symbols stay inside libidmatte: --exclude-libs).
add_library(idmatte_rank_decode OBJECT layer/rank_decode.cpp)
target_link_libraries(idmatte_rank_decode PRIVATE idmatte::fast_openexr_headers)
target_compile_options(idmatte_rank_decode PRIVATE -Wall -Wextra)
target_sources(idmatte PRIVATE $<TARGET_OBJECTS:idmatte_rank_decode>)
target_link_libraries(idmatte PRIVATE $<BUILD_INTERFACE:idmatte::fast_openexr>)
target_compile_options(idmatte PRIVATE -Wall -Wextra)
include(${PROJECT_SOURCE_DIR}/cmake/idmatte_load_order.cmake)
idmatte_load_heavy_dependencies_first(idmatte)
idmatte_install_library(idmatte EXPORT_NAME idmatte HEADERS ${PROJECT_SOURCE_DIR}/src/include)
install(FILES ${PROJECT_BINARY_DIR}/include/idmatte/version.h
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/idmatte COMPONENT devel)

# The shipped OCIO config (src/ocio/config.ocio), found by default_ocio_config() (color.h):
# next to the binaries and the Python package of the build tree, in share/idmatte/ocio once
# installed, and in the source tree as the last resort.
set(IDMATTE_OCIO_CONFIG ${PROJECT_SOURCE_DIR}/src/ocio/config.ocio)
set_source_files_properties(ops/color.cpp PROPERTIES COMPILE_DEFINITIONS
    "IDMATTE_SOURCE_OCIO_CONFIG=\"${IDMATTE_OCIO_CONFIG}\";IDMATTE_INSTALLED_OCIO_CONFIG=\"${CMAKE_INSTALL_PREFIX}/share/idmatte/ocio/config.ocio\"")
add_custom_command(OUTPUT ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/ocio/config.ocio
                          ${PROJECT_BINARY_DIR}/python/idmatte/ocio/config.ocio
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${IDMATTE_OCIO_CONFIG}
            ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/ocio/config.ocio
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${IDMATTE_OCIO_CONFIG}
            ${PROJECT_BINARY_DIR}/python/idmatte/ocio/config.ocio
    DEPENDS ${IDMATTE_OCIO_CONFIG}
    COMMENT "Copying the shipped OCIO config")
add_custom_target(idmatte_ocio_config ALL
    DEPENDS ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/ocio/config.ocio
            ${PROJECT_BINARY_DIR}/python/idmatte/ocio/config.ocio)
add_dependencies(idmatte idmatte_ocio_config)
install(FILES ${IDMATTE_OCIO_CONFIG} DESTINATION share/idmatte/ocio)
