# Robustness (docs/robustness.md, issue 8): the documented input limits, each hit with its exact
# error text; output safety of the real `mamm align` (killed part-way, failed writes); and, in a
# MAMM_FUZZ build, a deterministic run of every fuzz target on its seed corpus (label "fuzz").
mamm_add_test(test_robustness SOURCES test_limits.cpp test_interrupted_write.cpp DEPS mamm::io mamm::control)
target_compile_definitions(test_robustness PRIVATE MAMM_CLI="$<TARGET_FILE:mamm>")
add_dependencies(test_robustness mamm)

if(MAMM_FUZZ)
  mamm_add_fuzz_tests()  # fuzz/CMakeLists.txt: replay of the seeds, then a fixed-seed, fixed-count run
endif()
