mamm_add_test(test_control SOURCES test_load.cpp test_sequence.cpp test_sketch.cpp test_generate.cpp test_keyframes.cpp
              DEPS mamm::control mamm::align)
