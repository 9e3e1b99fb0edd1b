#include "mamm/motion/resample.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mamm::motion {

Motion resample(const Motion& motion, double fps) {
  if (!(fps > 0.0) || !std::isfinite(fps))
    throw std::invalid_argument("resample: fps must be positive");
  Motion out;
  out.skeleton = motion.skeleton;
  out.fps = fps;
  const int n_in = motion.frames();
  if (n_in == 0) {
    out.resize(0);
    return out;
  }
  const double span_frames = motion.duration() * fps;  // output frames spanned, minus one
  const int n_out = static_cast<int>(std::floor(span_frames + 1e-6)) + 1;
  out.resize(n_out);
  const int nj = motion.joints();
  for (int k = 0; k < n_out; ++k) {
    const double src = std::min(k / fps * motion.fps, static_cast<double>(n_in - 1));
    const int f0 = std::min(static_cast<int>(std::floor(src)), n_in - 1);
    const int f1 = std::min(f0 + 1, n_in - 1);
    const double w = src - f0;
    // a + w·(b − a) is exactly a where a == b, so constant translations (OFFSETs) stay exact.
    out.translations.row(k) = motion.translations.row(f0) +
                              w * (motion.translations.row(f1) - motion.translations.row(f0));
    for (int j = 0; j < nj; ++j) {
      out.rotation(k, j) = w == 0.0 ? motion.rotation(f0, j)
                                    : motion.rotation(f0, j).slerp(w, motion.rotation(f1, j));
    }
  }
  return out;
}

}  // namespace mamm::motion
