// Resampling a motion to another frame rate.
#pragma once

#include "mamm/motion/motion.hpp"

namespace mamm::motion {

/// The motion sampled at `fps` frames per second over the same duration: frame k lies at time
/// k / fps; floor(duration · fps) + 1 frames (a 1e-6 frame slack absorbs rounding of Frame Time).
/// Rotations are slerped, translations interpolated linearly. fps must be > 0.
Motion resample(const Motion& motion, double fps);

}  // namespace mamm::motion
