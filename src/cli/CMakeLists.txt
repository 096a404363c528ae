# The idmatte command: argument handling over the core (idmatte) and the sampler; nlohmann-json
# for --pick's JSON.
add_executable(idmatte_cli
    main.cpp
    args.cpp
    commands.cpp
    plan.cpp
    run.cpp
    help.cpp
    output.cpp
    batch.cpp
    graph.cpp
    view.cpp
    author.cpp
)
set_target_properties(idmatte_cli PROPERTIES OUTPUT_NAME idmatte)
target_link_libraries(idmatte_cli PRIVATE idmatte idmatte_nodes idmatte_sampler nlohmann_json::nlohmann_json
                                          Threads::Threads)
target_compile_options(idmatte_cli PRIVATE -Wall -Wextra)
install(TARGETS idmatte_cli RUNTIME DESTINATION bin)
