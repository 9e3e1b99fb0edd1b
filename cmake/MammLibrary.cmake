# mamm_add_stage(<stage> SOURCES ... [DEPS ...])
# Defines the static library mamm_<stage> with the alias mamm::<stage>, public headers under
# include/mamm/<stage>/, the project's warning flags, and the given dependencies.
function(mamm_add_stage stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(mamm_${stage} STATIC ${ARG_SOURCES})
  add_library(mamm::${stage} ALIAS mamm_${stage})
  target_include_directories(mamm_${stage} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(mamm_${stage} PUBLIC Eigen3::Eigen ${ARG_DEPS} PRIVATE mamm_flags)
endfunction()
