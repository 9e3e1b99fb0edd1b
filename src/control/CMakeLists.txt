find_package(nlohmann_json 3 REQUIRED)
mamm_add_stage(control SOURCES sequence.cpp load.cpp keyframes.cpp DEPS mamm::io mamm::motion)
target_link_libraries(mamm_control PRIVATE nlohmann_json::nlohmann_json)
