mamm_add_stage(motion SOURCES skeleton.cpp rotation.cpp forward_kinematics.cpp resample.cpp features.cpp trim.cpp)
target_sources(mamm_motion PRIVATE up_axis.cpp)
target_sources(mamm_motion PRIVATE feet.cpp)
target_sources(mamm_motion PRIVATE physical_quality.cpp)
