# The Blender add-on (blender/mamm_blender) in Debian's Blender 3.4, headless (tests/blender/run.sh;
# skipped, exit 77, only when blender is not installed). Added from python/CMakeLists.txt: the
# tests need the module target. blender.addon_zip makes the zip with scripts/blender-addon.sh; the
# others install it into a fresh user folder and reach the module through the add-on's preference.
set(zip ${CMAKE_CURRENT_BINARY_DIR}/mamm_blender.zip)
add_test(NAME blender.addon_zip COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/blender-addon.sh ${zip})
set_tests_properties(blender.addon_zip PROPERTIES FIXTURES_SETUP blender_zip LABELS blender)

# Import + align of the bundled clip, every frame compared with forward kinematics.
add_test(NAME blender.bundled
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${zip} $<TARGET_FILE_DIR:mamm_python>
                 ${CMAKE_CURRENT_BINARY_DIR}/bundled -- --bundled ${PROJECT_SOURCE_DIR}/data)
# Every BVH of the shared data through the add-on's importer, every frame (60 files, 28884 frames).
add_test(NAME blender.shared_data
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${zip} $<TARGET_FILE_DIR:mamm_python>
                 ${CMAKE_CURRENT_BINARY_DIR}/shared -- --shared ${MAMM_SHARED_DATA}/motion)
set_tests_properties(blender.bundled blender.shared_data PROPERTIES
                     FIXTURES_REQUIRED blender_zip SKIP_RETURN_CODE 77 LABELS "blender;python"
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
set_tests_properties(blender.shared_data PROPERTIES ENVIRONMENT
                     "PYTHONDONTWRITEBYTECODE=1;MAMM_REQUIRE_DIR=${MAMM_SHARED_DATA}/motion")
