mamm_add_test(test_motion SOURCES test_rotation.cpp test_features.cpp test_resample.cpp
              DEPS mamm::motion mamm::io)
