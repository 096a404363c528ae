# The compositing nodes (idmatte::nodes): thin wrappers over the core and OpenColorIO.
# Depends on the core (idmatte), OpenImageIO, OpenColorIO (private) and nlohmann-json (its
# values are the nodes' parameter type, so it is part of the public interface).
add_library(idmatte_nodes
    src/node.cpp
    src/evaluation.cpp
    src/result_cache.cpp
    src/source_io.cpp
    src/crypto_source.cpp
    src/keyer.cpp
    src/images.cpp
    src/transform.cpp
    src/ocio_cache.cpp
    src/color.cpp
    src/matte_input.cpp
    src/merge.cpp
    src/author_nodes.cpp
    src/graph.cpp
    src/looks.cpp
)
target_include_directories(idmatte_nodes PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
target_link_libraries(idmatte_nodes
    PUBLIC idmatte nlohmann_json::nlohmann_json
    PRIVATE idmatte::OpenColorIO)
target_compile_options(idmatte_nodes PRIVATE -Wall -Wextra)
# Installed as idmatte::nodes with its headers (include/idmatte/nodes.h, include/idmatte/nodes/).
idmatte_install_library(idmatte_nodes EXPORT_NAME nodes HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include)
