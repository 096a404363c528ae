# The reference sampler: scene JSON, filters, the ranking sample filter and its EXR writer.
# Depends on the core (manifests, rank images, atomic output) and nlohmann-json; the core never
# depends on it.
add_library(idmatte_sampler
    scene.cpp
    filter.cpp
    sampler.cpp
    render_writer.cpp
)
target_link_libraries(idmatte_sampler
    PUBLIC idmatte
    PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(idmatte_sampler PRIVATE -Wall -Wextra)
# Its headers live with the core's in src/include/idmatte (installed there).
idmatte_install_library(idmatte_sampler EXPORT_NAME sampler)
