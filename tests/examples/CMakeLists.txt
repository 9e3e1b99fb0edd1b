# Every example under examples/ runs as a test, with the built mamm, writing into the build tree.
foreach(example 01_sketch 02_waveform 03_labels 04_audio 05_motion)
  add_test(NAME example.${example} COMMAND bash ${PROJECT_SOURCE_DIR}/examples/${example}/run.sh)
  set_tests_properties(example.${example} PROPERTIES
    ENVIRONMENT "MAMM=$<TARGET_FILE:mamm>;OUT=${CMAKE_CURRENT_BINARY_DIR}/${example}"
    PASS_REGULAR_EXPRESSION "frames +[0-9]+ at 30 fps")
endforeach()
if(NOT MAMM_AUDIO_ENABLED)
  set_tests_properties(example.04_audio PROPERTIES DISABLED TRUE)
endif()
