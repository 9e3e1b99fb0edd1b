# Audio controls: decoding against sox, MFCC against the numpy reference (tools/mfcc_reference.py)
# on real clips from ../shared/data/audio, a pure tone's mel band, and exact error texts for bad files.
# The reference runs under Debian's /usr/bin/python3 (with numpy); tests that need it, sox or the
# shared clips are skipped when those are missing.
find_program(MAMM_SOX sox)
set(MAMM_REF_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python with numpy for tools/mfcc_reference.py")
set(ref_python "")
if(EXISTS "${MAMM_REF_PYTHON}")
  execute_process(COMMAND "${MAMM_REF_PYTHON}" -c "import numpy" RESULT_VARIABLE numpy_rc OUTPUT_QUIET ERROR_QUIET)
  if(numpy_rc EQUAL 0)
    set(ref_python "${MAMM_REF_PYTHON}")
  endif()
endif()
if(NOT ref_python)
  message(STATUS "mamm: MFCC reference tests skipped (${MAMM_REF_PYTHON} with numpy not found)")
endif()
set(sox "")
if(MAMM_SOX)
  set(sox "${MAMM_SOX}")
endif()

mamm_add_test(test_audio SOURCES test_mfcc.cpp test_audio_read.cpp test_mfcc_reference.cpp DEPS mamm::control)
target_compile_definitions(test_audio PRIVATE
  MAMM_REF_PYTHON="${ref_python}" MAMM_SOX="${sox}"
  MAMM_MFCC_REFERENCE="${PROJECT_SOURCE_DIR}/tools/mfcc_reference.py")

if(ref_python)
  add_test(NAME audio.mfcc_reference_self_test
           COMMAND "${ref_python}" "${PROJECT_SOURCE_DIR}/tools/mfcc_reference.py" --self-test)
  set_tests_properties(audio.mfcc_reference_self_test PROPERTIES PASS_REGULAR_EXPRESSION "self-test: ok")
endif()
