find_package(nlohmann_json 3 REQUIRED)
mamm_add_test(test_io SOURCES test_bvh_read.cpp test_bvh_roundtrip.cpp test_bvh_errors.cpp test_atomic_file.cpp
              test_gltf_write.cpp test_bvh_frame_writer.cpp test_decimal.cpp
              DEPS mamm::io mamm::motion nlohmann_json::nlohmann_json)

# glTF export through the real clients (tests/io/gltf_clients.test.mjs): the Khronos validator and
# three.js's GLTFLoader from web/node_modules (scripts/install-studio-deps.sh), against our forward
# kinematics as printed by mamm_fk_json (which the three.js BVH test below also reads).
add_executable(mamm_fk_json fk_json.cpp)
target_link_libraries(mamm_fk_json PRIVATE mamm::io mamm::motion nlohmann_json::nlohmann_json mamm_flags)
find_program(MAMM_NODE node)
if(MAMM_NODE AND EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/gltf-validator)
  add_test(NAME io_gltf_clients
           COMMAND ${MAMM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/gltf_clients.test.mjs)
  set_tests_properties(io_gltf_clients PROPERTIES TIMEOUT 300 ENVIRONMENT
    "MAMM_CLI=$<TARGET_FILE:mamm>;MAMM_FK_JSON=$<TARGET_FILE:mamm_fk_json>;MAMM_WEB=${PROJECT_SOURCE_DIR}/web;MAMM_DATA=${PROJECT_SOURCE_DIR}/data;MAMM_SHARED_DATA=${MAMM_SHARED_DATA};MAMM_OUT=${CMAKE_CURRENT_BINARY_DIR}/gltf_out")
else()
  message(STATUS "mamm: glTF client test off (needs node and web/node_modules: run scripts/install-studio-deps.sh)")
endif()

# The same files through Debian's Blender 3.4 glTF importer, headless (tests/io/gltf_blender.py).
find_program(MAMM_BLENDER blender)
if(MAMM_BLENDER)
  add_test(NAME io_gltf_blender
           COMMAND ${MAMM_BLENDER} -b --factory-startup --python-exit-code 1
                   --python ${CMAKE_CURRENT_SOURCE_DIR}/gltf_blender.py --
                   $<TARGET_FILE:mamm> $<TARGET_FILE:mamm_fk_json> ${PROJECT_SOURCE_DIR}/data
                   ${CMAKE_CURRENT_BINARY_DIR}/gltf_blender_out)
  set_tests_properties(io_gltf_blender PROPERTIES TIMEOUT 300)
else()
  message(STATUS "mamm: glTF Blender test off (no blender)")
endif()

# three.js' BVHLoader (web/node_modules) on what we write: every BVH of ../shared/data/motion and
# data/, Boxing_Toes.bvh and an alignment of each skeleton family (threejs_bvh.test.mjs). Not in
# sanitizer builds: the normal suite runs it, and under ASan re-writing 74 MB of BVH takes minutes.
find_program(MAMM_NODE node)
if(MAMM_NODE AND NOT MAMM_SANITIZE)
  add_test(NAME io_threejs_bvh COMMAND ${MAMM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/threejs_bvh.test.mjs)
  set_tests_properties(io_threejs_bvh PROPERTIES
    ENVIRONMENT "MAMM_CLI=$<TARGET_FILE:mamm>;MAMM_FK_JSON=$<TARGET_FILE:mamm_fk_json>;MAMM_WEB=${PROJECT_SOURCE_DIR}/web;MAMM_DATA=${PROJECT_SOURCE_DIR}/data;MAMM_SHARED_DATA=${MAMM_SHARED_DATA};MAMM_TEST_OUT=${CMAKE_CURRENT_BINARY_DIR}/threejs_bvh"
    SKIP_REGULAR_EXPRESSION "# SKIP" TIMEOUT 600)
else()
  message(STATUS "mamm: io_threejs_bvh off (MAMM_SANITIZE, or no node: scripts/install-studio-deps.sh)")
endif()
