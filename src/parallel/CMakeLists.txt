# parallel: the worker threads ot/ and patch/ cut their fixed-size pieces over, and the
# process-wide pool an alignment's many short jobs share (internal: no public header).
find_package(Threads REQUIRED)
add_library(mamm_parallel STATIC workers.cpp)
add_library(mamm::parallel ALIAS mamm_parallel)
target_include_directories(mamm_parallel PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(mamm_parallel PUBLIC Threads::Threads PRIVATE mamm_flags)
