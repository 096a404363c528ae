# The README's C++ examples, built and run by the tests so they never rot.
add_executable(example_extract_matte extract_matte.cpp)
target_link_libraries(example_extract_matte PRIVATE idmatte)
