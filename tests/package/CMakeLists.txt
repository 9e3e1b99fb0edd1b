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

