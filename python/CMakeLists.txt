# The pybind11 module `mamm` (numpy <-> Eigen; thin). Built against Debian's /usr/bin/python3 (the
# presets set Python3_EXECUTABLE and PYBIND11_FINDPYTHON). Import it with
#   PYTHONPATH=<build>/python /usr/bin/python3 -c "import mamm"
# Target mamm_python (the CLI owns the target name `mamm`); the file is mamm.<abi>.so.
# NO_EXTRAS: no LTO (its linker notes). bind_motion.cpp: Motion, BVH I/O; bind_control.cpp: controls;
# bind_align.cpp: align (through mamm::pipeline), metrics, the exception types; bind_stream.cpp:
# mamm.Stream (push/pull).
pybind11_add_module(mamm_python NO_EXTRAS mamm_module.cpp bind_motion.cpp bind_control.cpp bind_align.cpp bind_stream.cpp)
target_link_libraries(mamm_python PRIVATE mamm::ot mamm::io mamm::motion mamm::control mamm::patch
                                          mamm::align mamm::pipeline mamm_flags)
set_target_properties(mamm_python PROPERTIES OUTPUT_NAME mamm LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

if(MAMM_BUILD_TESTS)
  # pytest: the module against POT (python3-pot), its own contracts and the pipeline on data/.
  add_test(NAME python_pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python_pytest PROPERTIES
                       ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1;MAMM_CLI=$<TARGET_FILE:mamm>"
                       LABELS python)
endif()

if(MAMM_BUILD_TESTS)
  # The Blender add-on's tests (blender/mamm_blender) need this module.
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/blender ${PROJECT_BINARY_DIR}/tests/blender)
endif()
