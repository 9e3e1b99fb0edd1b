// Finding and dropping outlier frames at the start of a clip (ALGORITHM.md §1: the retargeted CMU
// clips start with a T-pose frame whose root jumps; left in, it dominates D_X).
#pragma once

#include "mamm/motion/motion.hpp"

namespace mamm::motion {

/// Number of leading frames (at most 10) each followed by a jump: the largest joint displacement
/// to the next frame exceeds 10 times the clip's median per-frame displacement (and 1e-3 of the
/// rest extent). 0 for an ordinary clip.
int leading_outliers(const Motion& motion);

/// The motion without its first `count` frames.
Motion drop_leading(const Motion& motion, int count);

}  // namespace mamm::motion
