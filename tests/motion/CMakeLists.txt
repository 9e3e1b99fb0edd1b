mamm_add_test(test_motion SOURCES test_rotation.cpp test_features.cpp test_resample.cpp test_feet.cpp
              test_physical_quality.cpp test_foot_lock.cpp test_pose_speed.cpp
              DEPS mamm::motion mamm::io)
