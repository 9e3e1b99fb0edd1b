// Internal to the motion stage: the one wrap of an angle, shared by decode() and the streaming
// decoder so that both integrate the heading to the same bits.
#pragma once

#include <cmath>
#include <numbers>

namespace mamm::motion {

/// `a` (radians) wrapped into (−π, π].
inline double wrap_angle(double a) {
  constexpr double kPi = std::numbers::pi;
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

}  // namespace mamm::motion
