# patch: temporal patches, patch distances, blending. Depends on Eigen and, for the threaded
# paths, the internal worker threads (parallel/).
mamm_add_stage(patch SOURCES patches.cpp DEPS mamm::parallel)
