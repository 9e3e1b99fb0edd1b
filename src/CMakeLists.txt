# One folder per pipeline stage; a stage depends only on stages to its left. The data types
# (Skeleton, Motion) live in motion/, which io/ reads and writes; ot/ is pure (Eigen only).
add_subdirectory(parallel)  # internal worker threads of ot/ and patch/
add_subdirectory(motion)
add_subdirectory(io)
add_subdirectory(ot)
add_subdirectory(control)
add_subdirectory(patch)
add_subdirectory(align)
add_subdirectory(report)
add_subdirectory(pipeline)
