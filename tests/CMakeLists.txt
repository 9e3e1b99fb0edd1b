# Tests mirror src/: tests/<stage>/ holds that stage's GoogleTest cases; tests/cli/ checks the
# command-line tool's behaviour and exact error texts through CTest.
set(MAMM_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Shared real test data (CMU BVH, audio); tests that need it are skipped when absent")

# mamm_add_test(<name> SOURCES ... DEPS ...): a GoogleTest executable registered with CTest.
function(mamm_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main mamm_flags)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support)
  target_compile_definitions(${name} PRIVATE
    MAMM_SHARED_DATA="${MAMM_SHARED_DATA}" MAMM_REPO_DATA="${PROJECT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_PREFIX "${name}.")
endfunction()

add_subdirectory(motion)
add_subdirectory(io)
add_subdirectory(ot)
add_subdirectory(patch)
add_subdirectory(align)
add_subdirectory(cli)
add_subdirectory(control)
add_subdirectory(audio)
add_subdirectory(studio)
add_subdirectory(examples)
add_subdirectory(robustness)
add_subdirectory(headers)
add_subdirectory(pipeline)
add_subdirectory(package)
add_subdirectory(report)
add_subdirectory(parallel)
