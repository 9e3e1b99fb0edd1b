mamm_add_test(test_pipeline SOURCES test_clean_motion.cpp test_library.cpp test_library_cache.cpp test_library_schedule.cpp DEPS mamm::pipeline mamm::io mamm::motion mamm::control)
target_include_directories(test_pipeline PRIVATE ${PROJECT_SOURCE_DIR}/bench)
