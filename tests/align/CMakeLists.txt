mamm_add_test(test_align SOURCES test_pyramid.cpp test_align_outcomes.cpp test_constraints.cpp test_warm_start.cpp
              DEPS mamm::align mamm::io mamm::motion mamm::control)
mamm_add_test(test_stream SOURCES test_stream.cpp DEPS mamm::align mamm::io mamm::motion)
