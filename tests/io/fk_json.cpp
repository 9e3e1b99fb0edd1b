// mamm_fk_json IN.bvh [--frames N]: our forward kinematics as JSON, for the tests that compare
// another reader's joint world positions with ours: three.js's BVHLoader (threejs_bvh.test.mjs)
// and GLTFLoader (gltf_clients.test.mjs), Blender's glTF importer (gltf_blender.py).
// mamm_fk_json --z-up IN.bvh OUT.bvh: writes the motion turned Z-up, as Blender exports it
// ((x, y, z) -> (x, -z, y), +90 degrees about X, applied to the root), for a Z-up test clip.
// Prints {"file", "fps", "frames" (the clip's count), "joints": [names], "end_sites": [joint index
// of each End Site], "rest_extent" (the skeleton height, file units), "gltf_scale"
// (io::gltf_unit_scale), "up" ("+y", "-z", ...: the motion::guess_up_axis that write_gltf uses by
// default), "sampled": [frame indices], "positions": a row of 3·#joints values per sampled frame,
// "end_site_positions": a row of 3·#end sites values per sampled frame} (file units). --frames N
// samples about N frames evenly, the first and the last included (default: every frame).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <vector>

#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/io/write_gltf.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/up_axis.hpp"

int main(int argc, char** argv) {
  const bool z_up = argc == 4 && std::string(argv[1]) == "--z-up";
  long wanted = 0;
  const bool sampled_args = argc == 4 && std::string(argv[2]) == "--frames";
  if (sampled_args) {
    char* end = nullptr;
    wanted = std::strtol(argv[3], &end, 10);
    if (*end != '\0' || wanted < 0) wanted = -1;
  }
  if ((argc != 2 && !z_up && !sampled_args) || wanted < 0) {
    std::fprintf(stderr,
                 "usage: mamm_fk_json IN.bvh [--frames N] | mamm_fk_json --z-up IN.bvh OUT.bvh\n");
    return 2;
  }
  try {
    using namespace mamm;
    if (z_up) {
      motion::Motion m = io::read_bvh(argv[2]);
      const Eigen::Quaterniond to_z(
          Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()));
      for (int f = 0; f < m.frames(); ++f) {
        m.translations.block<1, 3>(f, 0) = (to_z * m.translation(f, 0)).transpose();
        m.rotation(f, 0) = to_z * m.rotation(f, 0);
      }
      io::write_bvh(argv[3], m);
      return 0;
    }
    const motion::Motion m = io::read_bvh(argv[1]);
    const Eigen::MatrixXd fk = motion::forward_kinematics(m);
    const Eigen::MatrixXd ends = motion::end_site_positions(m);
    const motion::UpAxis up = motion::guess_up_axis(m.skeleton, fk);
    nlohmann::json j;
    const int n = m.frames();
    std::vector<int> sampled;
    if (wanted == 0 || wanted >= n) {
      for (int f = 0; f < n; ++f) sampled.push_back(f);
    } else {
      const int step = std::max(1, n / static_cast<int>(wanted));
      for (int f = 0; f < n; f += step) sampled.push_back(f);
      if (sampled.back() != n - 1) sampled.push_back(n - 1);
    }
    j["file"] = argv[1];
    j["fps"] = m.fps;
    j["frames"] = m.frames();
    nlohmann::json names = nlohmann::json::array();
    nlohmann::json end_sites = nlohmann::json::array();
    for (int k = 0; k < m.joints(); ++k) {
      names.push_back(m.skeleton.joints[static_cast<size_t>(k)].name);
      if (m.skeleton.joints[static_cast<size_t>(k)].end_site) end_sites.push_back(k);
    }
    j["joints"] = names;
    j["end_sites"] = end_sites;
    j["rest_extent"] = m.skeleton.rest_extent();
    j["gltf_scale"] = io::gltf_unit_scale(m.skeleton);
    j["up"] = std::string(up.positive ? "+" : "-") + static_cast<char>('x' + up.axis);
    j["sampled"] = sampled;
    auto rows = [&sampled](const Eigen::MatrixXd& a) {
      nlohmann::json out = nlohmann::json::array();
      for (const int r : sampled) {
        nlohmann::json row = nlohmann::json::array();
        for (Eigen::Index c = 0; c < a.cols(); ++c) row.push_back(a(r, c));
        out.push_back(row);
      }
      return out;
    };
    j["positions"] = rows(fk);
    j["end_site_positions"] = rows(ends);
    std::printf("%s\n", j.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mamm_fk_json: %s\n", e.what());
    return 1;
  }
}
