find_package(nlohmann_json 3 REQUIRED)
add_executable(mamm main.cpp cli.cpp cmd_bvh.cpp cmd_align.cpp cmd_control.cpp)
target_link_libraries(mamm PRIVATE mamm::io mamm::motion mamm::control mamm::align mamm::report nlohmann_json::nlohmann_json mamm_flags)
target_compile_definitions(mamm PRIVATE MAMM_VERSION="${PROJECT_VERSION}")
