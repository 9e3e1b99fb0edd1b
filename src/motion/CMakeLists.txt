mamm_add_stage(motion SOURCES skeleton.cpp rotation.cpp forward_kinematics.cpp resample.cpp features.cpp trim.cpp)
