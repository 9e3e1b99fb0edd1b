mamm_add_test(test_io SOURCES test_bvh_read.cpp test_bvh_roundtrip.cpp test_bvh_errors.cpp test_atomic_file.cpp
              DEPS mamm::io mamm::motion)
