# The installed C++ package: `cmake --install` of this build into a temporary prefix, then the
# project in consumer/ configured against it alone (find_package(mamm CONFIG REQUIRED)), built
# and run on the bundled clip (an alignment, written and read back). Not in sanitizer builds: a
# consumer would have to link the sanitizer runtimes too, and packaging has no memory errors to find.
if(MAMM_SANITIZE)
  message(STATUS "mamm: package tests off (MAMM_SANITIZE)")
  return()
endif()
add_test(NAME package_cmake_consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DCONSUMER=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cmake_consumer -DGENERATOR=${CMAKE_GENERATOR}
                 -DCXX=${CMAKE_CXX_COMPILER} -DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
                 -DCLIP=${PROJECT_SOURCE_DIR}/data/cmu_01_01_30fps.bvh
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake_consumer.cmake)
set_tests_properties(package_cmake_consumer PROPERTIES TIMEOUT 600 LABELS package)

# The installable Python package: `pip install .` into a fresh venv, then an alignment from another
# folder (pip_venv.sh). Needs python3-venv, python3-pip, python3-setuptools, python3-wheel; the
# module's CMake build gets this build's compiler launcher (ccache) and flags through CMAKE_ARGS.
# (python/ is added after tests/, so this looks for what python/ needs rather than its target.)
if(MAMM_BUILD_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development QUIET)
  find_package(pybind11 CONFIG QUIET)
endif()
if(MAMM_BUILD_PYTHON AND Python3_FOUND AND pybind11_FOUND)
  set(pip_cmake_args "-DMAMM_NATIVE=${MAMM_NATIVE} -DMAMM_WERROR=${MAMM_WERROR}")
  if(CMAKE_CXX_COMPILER_LAUNCHER)
    string(APPEND pip_cmake_args " -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}")
  endif()
  # The module's CMake build sits beside this build folder (build/ci -> build/ci-pip), at the same
  # depth, so that a compiler cache finds this build's objects under the same relative paths.
  add_test(NAME package_pip_venv
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pip_venv.sh ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/pip_venv ${PROJECT_SOURCE_DIR}/data/cmu_01_01_30fps.bvh)
  set_tests_properties(package_pip_venv PROPERTIES
                       ENVIRONMENT "CMAKE_ARGS=${pip_cmake_args};MAMM_PIP_BUILD_DIR=${PROJECT_BINARY_DIR}-pip"
                       TIMEOUT 900 LABELS "package;python")
else()
  message(STATUS "mamm: package_pip_venv off (the Python module is not built)")
endif()
