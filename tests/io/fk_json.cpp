// mamm_fk_json IN.bvh: our forward kinematics as JSON, for the glTF client test
// (tests/io/gltf_clients.test.mjs) to compare three.js's joint world positions with.
// mamm_fk_json --z-up IN.bvh OUT.bvh: writes the motion turned Z-up, as Blender exports it
// ((x, y, z) -> (x, -z, y), +90 degrees about X, applied to the root), for a Z-up test clip.
// Prints {"fps", "frames", "joints": [names], "end_sites": [joint index of each End Site],
// "rest_extent" (file units), "gltf_scale" (io::gltf_unit_scale), "up" ("+y", "-z", ...: the
// motion::guess_up_axis that write_gltf uses by default), "positions": #frames rows of
// 3·#joints values, "end_site_positions": #frames rows of 3·#end sites values} (file units).
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/io/write_gltf.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/up_axis.hpp"

int main(int argc, char** argv) {
  const bool z_up = argc == 4 && std::string(argv[1]) == "--z-up";
  if (argc != 2 && !z_up) {
    std::fprintf(stderr, "usage: mamm_fk_json IN.bvh | mamm_fk_json --z-up IN.bvh OUT.bvh\n");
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
    auto rows = [](const Eigen::MatrixXd& a) {
      nlohmann::json out = nlohmann::json::array();
      for (Eigen::Index r = 0; r < a.rows(); ++r) {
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
