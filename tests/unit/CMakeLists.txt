# Unit tests of the core, one file per source file of src/lib.
idmatte_add_unit_test(test_hash test_hash.cpp)
idmatte_add_unit_test(test_manifest test_manifest.cpp)
idmatte_add_unit_test(test_names test_names.cpp)
idmatte_add_unit_test(test_matte_list test_matte_list.cpp)
idmatte_add_unit_test(test_file test_file.cpp)
idmatte_add_unit_test(test_matte test_matte.cpp)
idmatte_add_unit_test(test_id_set test_id_set.cpp)
# The rank decoder and OpenImageIO in one process (two OpenEXR copies when IDMATTE_FAST_EXR).
idmatte_add_unit_test(test_fast_exr test_fast_exr.cpp)
idmatte_add_unit_test(test_validate test_validate.cpp)
idmatte_add_unit_test(test_output test_output.cpp)
idmatte_add_unit_test(test_cache test_cache.cpp)
idmatte_add_unit_test(test_lru_cache test_lru_cache.cpp)
idmatte_add_unit_test(test_layer test_layer.cpp)
idmatte_add_unit_test(test_rank_decode test_rank_decode.cpp)
idmatte_add_unit_test(test_sequence test_sequence.cpp)
idmatte_add_unit_test(test_error test_error.cpp)
# The reference sampler: scene parsing, rendering, the EXR writer.
idmatte_add_unit_test(test_scene test_scene.cpp)
idmatte_add_unit_test(test_sampler test_sampler.cpp)
# The nodes (nodes/): grading checked against OpenColorIO applied directly.
idmatte_add_unit_test(test_nodes_grade test_nodes_grade.cpp)
target_link_libraries(test_nodes_grade PRIVATE idmatte_nodes idmatte::OpenColorIO)
target_compile_definitions(test_nodes_grade PRIVATE
    IDMATTE_TEST_OCIO_CONFIG="${PROJECT_SOURCE_DIR}/src/ocio/config.ocio")
# The operations layer (src/lib/ops): one test file per source file.
idmatte_add_unit_test(test_beauty test_beauty.cpp)
idmatte_add_unit_test(test_metadata test_metadata.cpp)
idmatte_add_unit_test(test_info test_info.cpp)
idmatte_add_unit_test(test_color test_color.cpp)
idmatte_add_unit_test(test_write test_write.cpp)
# Authoring (src/lib/author): merge, encrypt, write_layers and pack against sampler truth.
idmatte_add_unit_test(test_author test_author.cpp)
idmatte_add_unit_test(test_picture test_picture.cpp)
