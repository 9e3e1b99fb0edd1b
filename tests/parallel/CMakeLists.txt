mamm_add_test(test_workers SOURCES test_workers.cpp DEPS mamm::parallel)
