mamm_add_stage(io SOURCES bvh_reader.cpp bvh_writer.cpp atomic_file.cpp DEPS mamm::motion)
