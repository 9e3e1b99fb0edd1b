mamm_add_stage(io SOURCES read_bvh.cpp write_bvh.cpp atomic_file.cpp DEPS mamm::motion)
