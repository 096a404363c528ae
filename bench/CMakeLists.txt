# The benchmark's floors (bench/run_bench.py, `make bench`): the same decode of a layer's channels
# against Debian's OpenEXR and against the OpenEXR of idmatte's rank decoder.
add_executable(floor_debian floor.cpp)
target_link_libraries(floor_debian PRIVATE OpenEXR::OpenEXR)
add_executable(floor_fast floor.cpp)
target_link_libraries(floor_fast PRIVATE idmatte::fast_openexr_headers idmatte::fast_openexr)
