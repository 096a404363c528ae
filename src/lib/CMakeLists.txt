# The core library. Depends on OpenImageIO, OpenEXR and nlohmann-json only.
add_library(idmatte
    hash.cpp
    manifest.cpp
    matte_list.cpp
    pattern.cpp
    selection.cpp
    file.cpp
    rank_image.cpp
    matte.cpp
    keyable.cpp
    pick.cpp
    validate.cpp
    output.cpp
    # the reference sampler
    scene.cpp
    filter.cpp
    sampler.cpp
    render_writer.cpp
    version.cpp
    decrypt.cpp
)
target_include_directories(idmatte PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src/include>)
target_link_libraries(idmatte
    PUBLIC OpenImageIO::OpenImageIO OpenEXR::OpenEXR
    PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(idmatte PUBLIC IDMATTE_VERSION="${PROJECT_VERSION}")
target_compile_options(idmatte PRIVATE -Wall -Wextra)
