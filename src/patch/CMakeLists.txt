# patch: temporal patches, patch distances, blending. Depends on Eigen and, for the threaded
# single-precision paths, the C++ thread library.
find_package(Threads REQUIRED)
mamm_add_stage(patch SOURCES patches.cpp DEPS Threads::Threads)
