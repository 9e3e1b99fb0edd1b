mamm_add_test(test_patch SOURCES test_patches.cpp DEPS mamm::patch)
