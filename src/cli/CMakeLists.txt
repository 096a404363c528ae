# The idmatte command. Depends on the core (idmatte), OpenColorIO (display transforms of colour
# outputs) and nlohmann-json (--info and --pick JSON).
add_executable(idmatte_cli
    main.cpp
    args.cpp
    commands.cpp
    output.cpp
    info.cpp
    batch.cpp
    graph.cpp
    view.cpp
)
set_target_properties(idmatte_cli PROPERTIES OUTPUT_NAME idmatte)
target_link_libraries(idmatte_cli PRIVATE idmatte idmatte_nodes idmatte_sampler idmatte::OpenColorIO nlohmann_json::nlohmann_json
                                          Threads::Threads)
target_compile_options(idmatte_cli PRIVATE -Wall -Wextra)
# The shipped display config: copied next to the binary (bin/ocio/config.ocio), installed to
# share/idmatte/ocio, and found in the source tree as the last resort. $OCIO overrides all.
target_compile_definitions(idmatte_cli PRIVATE
    IDMATTE_SOURCE_OCIO_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/ocio/config.ocio")
add_custom_command(TARGET idmatte_cli POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E make_directory $<TARGET_FILE_DIR:idmatte_cli>/ocio
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/ocio/config.ocio
            $<TARGET_FILE_DIR:idmatte_cli>/ocio/config.ocio)
install(TARGETS idmatte_cli RUNTIME DESTINATION bin)
install(FILES ocio/config.ocio DESTINATION share/idmatte/ocio)
