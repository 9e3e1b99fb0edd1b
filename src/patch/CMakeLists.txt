mamm_add_stage(patch SOURCES patches.cpp)
