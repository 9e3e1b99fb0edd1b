mamm_add_test(test_io SOURCES test_bvh_read.cpp test_bvh_roundtrip.cpp test_bvh_errors.cpp test_atomic_file.cpp
              DEPS mamm::io mamm::motion)

# Our forward kinematics of a BVH file as JSON, for comparing other readers with it.
find_package(nlohmann_json 3 REQUIRED)
add_executable(bvh_fk_dump bvh_fk_dump.cpp)
target_link_libraries(bvh_fk_dump PRIVATE mamm::io mamm::motion nlohmann_json::nlohmann_json mamm_flags)

# three.js' BVHLoader (web/node_modules) on what we write: every BVH of ../shared/data/motion and
# data/, Boxing_Toes.bvh and an alignment of each skeleton family (threejs_bvh.test.mjs). Not in
# sanitizer builds: the normal suite runs it, and under ASan re-writing 74 MB of BVH takes minutes.
find_program(MAMM_NODE node)
if(MAMM_NODE AND NOT MAMM_SANITIZE)
  add_test(NAME io_threejs_bvh COMMAND ${MAMM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/threejs_bvh.test.mjs)
  set_tests_properties(io_threejs_bvh PROPERTIES
    ENVIRONMENT "MAMM_CLI=$<TARGET_FILE:mamm>;MAMM_FK_DUMP=$<TARGET_FILE:bvh_fk_dump>;MAMM_WEB=${PROJECT_SOURCE_DIR}/web;MAMM_DATA=${PROJECT_SOURCE_DIR}/data;MAMM_SHARED_DATA=${MAMM_SHARED_DATA};MAMM_TEST_OUT=${CMAKE_CURRENT_BINARY_DIR}/threejs_bvh"
    SKIP_REGULAR_EXPRESSION "# SKIP" TIMEOUT 600)
else()
  message(STATUS "mamm: io_threejs_bvh off (MAMM_SANITIZE, or no node: scripts/install-studio-deps.sh)")
endif()
