mamm_add_test(test_control SOURCES test_load.cpp test_sequence.cpp test_keyframes.cpp
              DEPS mamm::control)
