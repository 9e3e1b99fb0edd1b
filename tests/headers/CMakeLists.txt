# Every public header compiles on its own (it includes what it uses): one translation unit per
# header under include/mamm, built as an object library with the project's warnings.
file(GLOB_RECURSE mamm_public_headers RELATIVE ${PROJECT_SOURCE_DIR}/include CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/include/mamm/*.hpp)
set(units)
foreach(h IN LISTS mamm_public_headers)
  string(REPLACE "/" "_" stem "${h}")
  string(REPLACE ".hpp" ".cpp" stem "${stem}")
  set(unit ${CMAKE_CURRENT_BINARY_DIR}/units/${stem})
  file(CONFIGURE OUTPUT ${unit} CONTENT "#include \"${h}\"  // and nothing before it\n")
  list(APPEND units ${unit})
endforeach()
find_package(nlohmann_json 3 REQUIRED)
add_library(mamm_header_check OBJECT ${units})
target_include_directories(mamm_header_check PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(mamm_header_check PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json mamm_flags)
# A test so that ctest reports it: the build of the units above must succeed.
add_test(NAME headers_compile_alone
         COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target mamm_header_check)
