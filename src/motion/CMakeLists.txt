mamm_add_stage(motion SOURCES skeleton.cpp rotation.cpp forward_kinematics.cpp resample.cpp features.cpp trim.cpp
               DEPS mamm::parallel)
target_sources(mamm_motion PRIVATE up_axis.cpp)
target_sources(mamm_motion PRIVATE feet.cpp)
target_sources(mamm_motion PRIVATE physical_quality.cpp)
target_sources(mamm_motion PRIVATE foot_lock.cpp)
target_sources(mamm_motion PRIVATE stream_decode.cpp)
target_sources(mamm_motion PRIVATE pose_speed.cpp)
