find_package(nlohmann_json 3 REQUIRED)
mamm_add_stage(io SOURCES read_bvh.cpp write_bvh.cpp write_gltf.cpp write_motion.cpp atomic_file.cpp
               DEPS mamm::motion mamm::parallel)
target_link_libraries(mamm_io PRIVATE nlohmann_json::nlohmann_json)
