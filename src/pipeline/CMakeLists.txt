find_package(nlohmann_json 3 REQUIRED)
# The one path from files and options to an aligned motion and its report, behind the CLI, the
# Python module and the studio.
mamm_add_stage(pipeline SOURCES run_options.cpp prepared_original.cpp library_cache.cpp prepared_control.cpp run_alignment.cpp report.cpp
               library_schedule.cpp
               preview.cpp suggest_keyframes.cpp stream_motion.cpp
               DEPS mamm::align mamm::control mamm::motion mamm::io mamm::patch nlohmann_json::nlohmann_json)
target_compile_definitions(mamm_pipeline PRIVATE MAMM_VERSION="${PROJECT_VERSION}")
# The preparation code's hash, part of every library cache's key (docs/libraries.md): a cache
# written by other preparation code, another compiler or other flags is rebuilt, never used.
file(GLOB mamm_preparation_sources CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/motion/*.cpp ${PROJECT_SOURCE_DIR}/include/mamm/motion/*.hpp
     ${PROJECT_SOURCE_DIR}/src/io/read_bvh.cpp ${PROJECT_SOURCE_DIR}/src/io/decimal.hpp
     ${PROJECT_SOURCE_DIR}/include/mamm/io/read_bvh.hpp
     ${CMAKE_CURRENT_SOURCE_DIR}/prepared_original.cpp ${CMAKE_CURRENT_SOURCE_DIR}/library_cache.cpp
     ${PROJECT_SOURCE_DIR}/include/mamm/pipeline/prepared_original.hpp
     ${PROJECT_SOURCE_DIR}/include/mamm/pipeline/library_cache.hpp)
list(SORT mamm_preparation_sources)
string(REPLACE ";" "|" mamm_preparation_files "${mamm_preparation_sources}")
set(mamm_preparation_hash ${CMAKE_CURRENT_BINARY_DIR}/generated/mamm_preparation_hash.hpp)
add_custom_command(
  OUTPUT ${mamm_preparation_hash}
  COMMAND ${CMAKE_COMMAND} -DOUT=${mamm_preparation_hash} -DNAME=MAMM_PREPARATION_HASH
          -DROOT=${PROJECT_SOURCE_DIR} -DFILES=${mamm_preparation_files}
          "-DEXTRA=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} native=${MAMM_NATIVE}"
          -P ${PROJECT_SOURCE_DIR}/cmake/MammHashFiles.cmake
  DEPENDS ${mamm_preparation_sources} ${PROJECT_SOURCE_DIR}/cmake/MammHashFiles.cmake
  COMMENT "Hashing the preparation code for the library cache's key" VERBATIM)
target_sources(mamm_pipeline PRIVATE ${mamm_preparation_hash})
target_include_directories(mamm_pipeline PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
