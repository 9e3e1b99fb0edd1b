# mamm-studio: the local web app (cpp-httplib on 127.0.0.1, the page from web/).
# Switches itself off when Debian's libcpp-httplib-dev is missing (scripts/install-studio-deps.sh).
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(MAMM_HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
endif()
find_package(nlohmann_json 3 QUIET)
if(NOT MAMM_HTTPLIB_FOUND OR NOT nlohmann_json_FOUND)
  message(STATUS "mamm: studio off (install libcpp-httplib-dev and nlohmann-json3-dev, "
                 "or run scripts/install-studio-deps.sh)")
  set(MAMM_STUDIO_BUILT OFF PARENT_SCOPE)
  return()
endif()
find_package(Threads REQUIRED)
set(MAMM_STUDIO_BUILT ON PARENT_SCOPE)

# The HTTP-free core (request parsing, alignment jobs, result encoding), shared by the server
# and the latency benchmark.
add_library(mamm_studio_core STATIC request.cpp studio_core.cpp jobs.cpp workspaces.cpp access.cpp
            live.cpp)
target_include_directories(mamm_studio_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mamm_studio_core PUBLIC mamm::io mamm::motion mamm::align mamm::control mamm::pipeline
                      nlohmann_json::nlohmann_json Threads::Threads PRIVATE mamm_flags)

add_executable(mamm-studio main.cpp server.cpp)
target_link_libraries(mamm-studio PRIVATE mamm_studio_core PkgConfig::MAMM_HTTPLIB mamm_flags)
target_compile_definitions(mamm-studio PRIVATE
  MAMM_VERSION="${PROJECT_VERSION}"
  MAMM_STUDIO_WEB_DIR="${PROJECT_SOURCE_DIR}/web"
  MAMM_STUDIO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

# Re-alignment latency of a 300-frame sketch (prints medians; never passes or fails on time).
add_executable(bench_studio bench_studio.cpp)
target_link_libraries(bench_studio PRIVATE mamm_studio_core mamm_flags)
target_compile_definitions(bench_studio PRIVATE MAMM_STUDIO_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
