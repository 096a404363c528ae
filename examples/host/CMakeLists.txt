# A host application of idmatte: built OUTSIDE the idmatte tree, against an installed idmatte.
#   cmake --install build --prefix P
#   cmake -S examples/host -B host-build -DCMAKE_PREFIX_PATH=P && cmake --build host-build
# `make test` does this (ctest entry host_example, tests/host_example.cmake).
cmake_minimum_required(VERSION 3.20)
project(idmatte_host LANGUAGES CXX)

find_package(idmatte 0.2 CONFIG REQUIRED COMPONENTS nodes)
message(STATUS "idmatte ${idmatte_VERSION} from ${idmatte_DIR}")

add_executable(host_matte host_matte.cpp)
target_compile_features(host_matte PRIVATE cxx_std_17)
target_link_libraries(host_matte PRIVATE idmatte::idmatte)

# The nodes: load a graph file and evaluate it (idmatte::nodes).
add_executable(host_graph host_graph.cpp)
target_compile_features(host_graph PRIVATE cxx_std_17)
target_link_libraries(host_graph PRIVATE idmatte::nodes)
