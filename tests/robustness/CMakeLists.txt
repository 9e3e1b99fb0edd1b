# Robustness (docs/robustness.md, issue 8): the documented input limits, each hit with its exact
# error text; output safety of the real `mamm align` (killed part-way, failed writes); and, in a
# MAMM_FUZZ build, a bounded run of every fuzz target on its seed corpus (label "fuzz").
mamm_add_test(test_robustness SOURCES test_limits.cpp test_interrupted_write.cpp DEPS mamm::io mamm::control)
target_compile_definitions(test_robustness PRIVATE MAMM_CLI="$<TARGET_FILE:mamm>")
add_dependencies(test_robustness mamm)

if(MAMM_FUZZ)
  # Seconds each target runs under CTest; scripts/fuzz.sh runs longer campaigns.
  set(MAMM_FUZZ_TEST_SECONDS 20 CACHE STRING "Seconds each fuzz target runs as a CTest case")
  foreach(t IN LISTS MAMM_FUZZ_TARGETS)
    set(work ${CMAKE_CURRENT_BINARY_DIR}/fuzz/${t})
    file(MAKE_DIRECTORY ${work}/corpus ${work}/artifacts)
    set(args -max_total_time=${MAMM_FUZZ_TEST_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
             -artifact_prefix=${work}/artifacts/)
    if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/dict/${t}.dict)
      list(APPEND args -dict=${PROJECT_SOURCE_DIR}/fuzz/dict/${t}.dict)
    endif()
    # New inputs go to the build tree's corpus; the seeds and the regression inputs are only read.
    set(dirs ${work}/corpus ${PROJECT_SOURCE_DIR}/fuzz/corpus/${t})
    if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/regressions/${t})
      list(APPEND dirs ${PROJECT_SOURCE_DIR}/fuzz/regressions/${t})
    endif()
    add_test(NAME fuzz.${t} COMMAND fuzz_${t} ${args} ${dirs})
    math(EXPR limit "${MAMM_FUZZ_TEST_SECONDS} + 120")
    set_tests_properties(fuzz.${t} PROPERTIES LABELS fuzz TIMEOUT ${limit})
  endforeach()
endif()
