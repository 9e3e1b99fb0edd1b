// bvh_fk_dump IN.bvh [--frames N]: our forward kinematics of a BVH file as JSON on stdout, for the
// tests that compare another reader's joint positions with ours (threejs_bvh.test.mjs).
//   {"file", "frames" (the clip's count), "fps", "rest_extent" (the skeleton height, file units),
//    "joints": [names in file order], "sampled": [frame indices],
//    "positions": [[x0, y0, z0, x1, ...] per sampled frame: joint j's world position, file units]}
// --frames N samples about N frames evenly, the first and the last included (default: every one).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/forward_kinematics.hpp"

using namespace mamm;

int main(int argc, char** argv) {
  std::string in;
  long wanted = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc) {
      wanted = std::strtol(argv[++i], nullptr, 10);
    } else if (in.empty() && a.rfind("--", 0) != 0) {
      in = a;
    } else {
      in.clear();
      break;
    }
  }
  if (in.empty() || wanted < 0) {
    std::fprintf(stderr, "usage: bvh_fk_dump IN.bvh [--frames N]\n");
    return 2;
  }
  try {
    const motion::Motion m = io::read_bvh(in);
    const Eigen::MatrixXd fk = motion::forward_kinematics(m);
    std::vector<int> sampled;
    const int n = m.frames();
    if (wanted == 0 || wanted >= n) {
      for (int f = 0; f < n; ++f) sampled.push_back(f);
    } else {
      const int step = std::max(1, n / static_cast<int>(wanted));
      for (int f = 0; f < n; f += step) sampled.push_back(f);
      if (sampled.back() != n - 1) sampled.push_back(n - 1);
    }
    nlohmann::json out;
    out["file"] = in;
    out["frames"] = n;
    out["fps"] = m.fps;
    out["rest_extent"] = m.skeleton.rest_extent();
    nlohmann::json names = nlohmann::json::array();
    for (const motion::Joint& j : m.skeleton.joints) names.push_back(j.name);
    out["joints"] = names;
    out["sampled"] = sampled;
    nlohmann::json rows = nlohmann::json::array();
    for (int f : sampled) {
      std::vector<double> row(fk.cols());
      for (Eigen::Index c = 0; c < fk.cols(); ++c) row[static_cast<size_t>(c)] = fk(f, c);
      rows.push_back(row);
    }
    out["positions"] = rows;
    std::printf("%s\n", out.dump().c_str());
  } catch (const io::IoError& e) {
    std::fprintf(stderr, "bvh_fk_dump: %s\n", e.what());
    return 1;
  }
  return 0;
}
