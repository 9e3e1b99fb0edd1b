# mamm_add_stage(<stage> SOURCES ... [DEPS ...])
# Defines the static library mamm_<stage> with the alias mamm::<stage>, public headers under
# include/mamm/<stage>/, the project's warning flags, and the given dependencies. Each stage is
# installed and exported as mamm::<stage> (cmake/MammInstall.cmake); the warning flags stay out
# of what an installed package hands its users.
function(mamm_add_stage stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(mamm_${stage} STATIC ${ARG_SOURCES})
  add_library(mamm::${stage} ALIAS mamm_${stage})
  set_target_properties(mamm_${stage} PROPERTIES EXPORT_NAME ${stage})
  target_include_directories(mamm_${stage} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(mamm_${stage} PUBLIC Eigen3::Eigen ${ARG_DEPS} PRIVATE $<BUILD_INTERFACE:mamm_flags>)
  set_property(GLOBAL APPEND PROPERTY MAMM_INSTALLED_TARGETS mamm_${stage})
endfunction()
