# One folder per pipeline stage; a stage depends only on stages to its left
# (io -> motion; ot is pure and depends on nothing but Eigen).
add_subdirectory(motion)
add_subdirectory(io)
add_subdirectory(ot)
