# parallel: the worker threads ot/ and patch/ cut their fixed-size pieces over, and the
# process-wide pool an alignment's many short jobs share (internal: no public header).
find_package(Threads REQUIRED)
add_library(mamm_parallel STATIC workers.cpp)
add_library(mamm::parallel ALIAS mamm_parallel)
set_target_properties(mamm_parallel PROPERTIES EXPORT_NAME parallel)
target_include_directories(mamm_parallel PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>)
target_link_libraries(mamm_parallel PUBLIC Threads::Threads PRIVATE $<BUILD_INTERFACE:mamm_flags>)
set_property(GLOBAL APPEND PROPERTY MAMM_INSTALLED_TARGETS mamm_parallel)
