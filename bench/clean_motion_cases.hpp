// The controls of the clean-motion figures (issue "Motion that looks right"): a sketched circle
// lasting 20 s, a 12 s sine, labels, a music clip and another motion, each with and without loop.
// Shared by bench_clean_motion (every clip of ../shared/data/motion) and
// tests/pipeline/test_clean_motion.cpp (one clip of each skeleton family).
#pragma once

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "mamm/control/sequence.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::clean_motion {

/// One control of the set, ready to align under `options` (the working rate).
struct Control {
  std::string name;
  pipeline::PreparedControl control;
};

/// The five controls at options.fps: "circle 20 s", "sine 12 s", "labels", "music", "motion"
/// (the music and the motion from the shared data folder; skipped when it is absent).
inline std::vector<Control> controls(const pipeline::RunOptions& options,
                                     const std::filesystem::path& shared_data) {
  std::vector<Control> out;
  const double fps = options.fps;
  {
    control::Sequence s;
    s.kind = "sketch";
    s.fps = fps;
    const int n = static_cast<int>(std::lround(20.0 * fps));
    s.values.resize(n, 2);
    for (int f = 0; f < n; ++f) {  // one circle every 5 s, unit radius (as a sketch is scaled)
      const double a = 2.0 * std::numbers::pi * f / (5.0 * fps);
      s.values(f, 0) = std::cos(a);
      s.values(f, 1) = std::sin(a);
    }
    out.push_back({"circle 20 s", pipeline::prepare_control(s, options, "circle")});
  }
  {
    control::Sequence s;
    s.kind = "wave";
    s.fps = fps;
    const int n = static_cast<int>(std::lround(12.0 * fps));
    s.values.resize(n, 1);
    for (int f = 0; f < n; ++f) s.values(f, 0) = std::sin(2.0 * std::numbers::pi * f / (2.0 * fps));
    out.push_back({"sine 12 s", pipeline::prepare_control(s, options, "sine")});
  }
  {
    control::Sequence s;
    s.kind = "labels";
    s.fps = fps;
    const int n = static_cast<int>(std::lround(12.0 * fps));
    s.values = Eigen::MatrixXd::Zero(n, 2);
    for (int f = 0; f < n; ++f)
      s.values(f, (f / static_cast<int>(3 * fps)) % 2) = 1.0;  // A B A B, 3 s each
    s.labels = {"A", "B"};
    out.push_back({"labels", pipeline::prepare_control(s, options, "labels")});
  }
  const std::filesystem::path music = shared_data / "audio" / "music" / "loop_compus.flac";
  if (std::filesystem::exists(music)) {
    pipeline::RunOptions o = options;
    o.control_type = control::Kind::Audio;
    o.control_range = pipeline::SecondsRange{0.0, 10.0};
    out.push_back({"music", pipeline::prepare_control(music.string(), o)});
  }
  const std::filesystem::path other = shared_data / "motion" / "cmu_mb" / "01_01.bvh";
  if (std::filesystem::exists(other)) {
    pipeline::RunOptions o = options;
    o.control_type = control::Kind::Motion;
    o.control_range = pipeline::SecondsRange{2.0, 12.0};
    out.push_back({"motion", pipeline::prepare_control(other.string(), o)});
  }
  return out;
}

}  // namespace mamm::clean_motion
