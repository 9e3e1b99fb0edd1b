// glTF writer: the container (GLB chunks, .gltf data URI), the document's structure (nodes =
// joints + End Sites + the mesh node, skin, accessor counts and min/max, unit quaternions), the
// unit and axis conversion, the animation replayed here (node TRS composed per frame) against our
// forward kinematics, and the errors (bad extension, unwritable path -> IoError naming the file).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_gltf.hpp"
#include "mamm/io/write_motion.hpp"
#include "mamm/motion/forward_kinematics.hpp"

namespace mamm::io {
namespace {

using nlohmann::json;

motion::Motion sample_clip() {
  return read_bvh(std::string(MAMM_REPO_DATA) + "/cmu_01_01_30fps.bvh");
}

uint32_t u32(const std::string& s, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

// The JSON and the binary chunk of a .glb.
struct Glb {
  json doc;
  std::string bin;
};

Glb split_glb(const std::string& glb) {
  EXPECT_GE(glb.size(), 28U);
  EXPECT_EQ(u32(glb, 0), 0x46546C67U);  // "glTF"
  EXPECT_EQ(u32(glb, 4), 2U);
  EXPECT_EQ(u32(glb, 8), glb.size());
  const uint32_t json_len = u32(glb, 12);
  EXPECT_EQ(u32(glb, 16), 0x4E4F534AU);  // "JSON"
  EXPECT_EQ(json_len % 4, 0U);
  const uint32_t bin_len = u32(glb, 20 + json_len);
  EXPECT_EQ(u32(glb, 24 + json_len), 0x004E4942U);  // "BIN\0"
  EXPECT_EQ(28 + json_len + bin_len, glb.size());
  return {json::parse(glb.substr(20, json_len)), glb.substr(28 + json_len, bin_len)};
}

// Accessor `index` read as floats (every component, element-major).
std::vector<float> floats(const Glb& g, int index) {
  const json& a = g.doc["accessors"][index];
  EXPECT_EQ(a["componentType"], 5126);
  const json& v = g.doc["bufferViews"][a["bufferView"].get<int>()];
  const size_t width = a["type"] == "SCALAR" ? 1
                       : a["type"] == "VEC3" ? 3
                       : a["type"] == "VEC4" ? 4
                                             : 16;
  const size_t n = a["count"].get<size_t>() * width;
  EXPECT_EQ(v["byteLength"].get<size_t>(), n * sizeof(float));
  EXPECT_EQ(v["byteOffset"].get<size_t>() % 4, 0U);
  std::vector<float> out(n);
  std::memcpy(out.data(), g.bin.data() + v["byteOffset"].get<size_t>(), n * sizeof(float));
  return out;
}

Eigen::Vector3d vec3(const json& j) {
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

TEST(GltfUnits, TheUnitNearestAHumanHeight) {
  auto skeleton_of_height = [](double h) {
    motion::Skeleton s;
    s.joints.push_back({"Hips", -1, Eigen::Vector3d::Zero(), {}, Eigen::Vector3d(0, h, 0)});
    return s;
  };
  EXPECT_EQ(gltf_unit_scale(skeleton_of_height(170.0)), 0.01);          // centimetres
  EXPECT_EQ(gltf_unit_scale(skeleton_of_height(1.75)), 1.0);            // metres
  EXPECT_EQ(gltf_unit_scale(skeleton_of_height(1700.0)), 0.001);        // millimetres
  EXPECT_EQ(gltf_unit_scale(skeleton_of_height(67.0)), 0.0254);         // inches
  EXPECT_EQ(gltf_unit_scale(skeleton_of_height(30.0)), 0.0254 / 0.45);  // CMU ASF units
  EXPECT_EQ(gltf_unit_scale(skeleton_of_height(120.0)), 0.01);          // a child, in centimetres
}

TEST(GltfUnits, AxesAreRotationsTakingUpToPlusY) {
  for (int axis = 0; axis < 3; ++axis) {
    for (bool positive : {true, false}) {
      const motion::UpAxis up{axis, positive};
      const Eigen::Matrix3d a = gltf_axes(up);
      EXPECT_NEAR(a.determinant(), 1.0, 1e-15);
      EXPECT_TRUE((a * a.transpose()).isIdentity(1e-15));
      EXPECT_TRUE((a * up.vector()).isApprox(Eigen::Vector3d::UnitY()));
    }
  }
  // Blender's convention: Z up, -Y forward -> glTF's Y up, +Z forward.
  EXPECT_TRUE(
      (gltf_axes({2, true}) * Eigen::Vector3d(1, 2, 3)).isApprox(Eigen::Vector3d(1, 3, -2)));
  EXPECT_TRUE(gltf_axes({1, true}).isIdentity());
}

TEST(GltfWrite, ContainerByExtension) {
  EXPECT_EQ(gltf_container_for("a/b.glb"), GltfContainer::Glb);
  EXPECT_EQ(gltf_container_for("B.GLB"), GltfContainer::Glb);
  EXPECT_EQ(gltf_container_for("x.gltf"), GltfContainer::Gltf);
  EXPECT_FALSE(gltf_container_for("x.bvh"));
  EXPECT_FALSE(gltf_container_for("glb"));
}

TEST(GltfWrite, StructureOfTheSampleClip) {
  const motion::Motion m = sample_clip();
  const Glb g = split_glb(format_gltf(m, GltfContainer::Glb));
  const json& d = g.doc;
  EXPECT_EQ(d["asset"]["version"], "2.0");
  int end_sites = 0;
  for (const motion::Joint& j : m.skeleton.joints) end_sites += j.end_site ? 1 : 0;
  // One node per joint, one per End Site, one for the mesh.
  ASSERT_EQ(d["nodes"].size(), static_cast<size_t>(m.joints() + end_sites + 1));
  for (int j = 0; j < m.joints(); ++j) {
    EXPECT_EQ(d["nodes"][j]["name"], m.skeleton.joints[static_cast<size_t>(j)].name);
    for (const json& c : d["nodes"][j].value("children", json::array())) {
      if (c.get<int>() < m.joints()) {
        EXPECT_EQ(m.skeleton.joints[c.get<size_t>()].parent, j);
      }
    }
  }
  EXPECT_EQ(d["scenes"][0]["nodes"], json({0, m.joints() + end_sites}));
  const json& skin = d["skins"][0];
  EXPECT_EQ(skin["joints"].size(), static_cast<size_t>(m.joints() + end_sites));
  EXPECT_EQ(d["accessors"][skin["inverseBindMatrices"].get<int>()]["count"],
            m.joints() + end_sites);
  // The mesh: 24 vertices per bone, POSITION's min/max equal to its values' range.
  const json& attributes = d["meshes"][0]["primitives"][0]["attributes"];
  const json& pa = d["accessors"][attributes["POSITION"].get<int>()];
  EXPECT_EQ(pa["count"].get<int>() % 24, 0);
  const std::vector<float> pos = floats(g, attributes["POSITION"].get<int>());
  for (int c = 0; c < 3; ++c) {
    float lo = pos[static_cast<size_t>(c)], hi = lo;
    for (size_t i = static_cast<size_t>(c); i < pos.size(); i += 3) {
      lo = std::min(lo, pos[i]);
      hi = std::max(hi, pos[i]);
    }
    EXPECT_EQ(pa["min"][c].get<double>(), static_cast<double>(lo));
    EXPECT_EQ(pa["max"][c].get<double>(), static_cast<double>(hi));
  }
  const std::vector<float> normals = floats(g, attributes["NORMAL"].get<int>());
  for (size_t i = 0; i < normals.size(); i += 3)
    EXPECT_NEAR(std::hypot(normals[i], normals[i + 1], normals[i + 2]), 1.0, 1e-6);
  const std::vector<float> weights = floats(g, attributes["WEIGHTS_0"].get<int>());
  for (size_t i = 0; i < weights.size(); i += 4) EXPECT_EQ(weights[i], 1.0f);

  // The animation: times f / fps, one translation channel (the root's: the sample's other joints
  // keep their OFFSETs), a rotation channel per rotating joint, unit quaternions.
  const json& anim = d["animations"][0];
  const json& times = d["accessors"][anim["samplers"][0]["input"].get<int>()];
  EXPECT_EQ(times["count"], m.frames());
  EXPECT_EQ(times["min"][0].get<double>(), 0.0);
  EXPECT_EQ(times["max"][0].get<double>(),
            static_cast<double>(static_cast<float>((m.frames() - 1) / m.fps)));
  int translations = 0;
  for (const json& ch : anim["channels"]) {
    const json& sampler = anim["samplers"][ch["sampler"].get<int>()];
    EXPECT_EQ(sampler["interpolation"], "LINEAR");
    const int out = sampler["output"].get<int>();
    EXPECT_EQ(d["accessors"][out]["count"], m.frames());
    if (ch["target"]["path"] == "translation") {
      ++translations;
      EXPECT_EQ(ch["target"]["node"], 0);
    } else {
      ASSERT_EQ(ch["target"]["path"], "rotation");
      const std::vector<float> q = floats(g, out);
      for (size_t i = 0; i < q.size(); i += 4) {
        EXPECT_NEAR(std::sqrt(q[i] * q[i] + q[i + 1] * q[i + 1] + q[i + 2] * q[i + 2] +
                              q[i + 3] * q[i + 3]),
                    1.0, 1e-6);
        if (i >= 4) {  // each on the side of the previous frame's
          EXPECT_GE(
              q[i] * q[i - 4] + q[i + 1] * q[i - 3] + q[i + 2] * q[i - 2] + q[i + 3] * q[i - 1],
              0.0f);
        }
      }
    }
  }
  EXPECT_EQ(translations, 1);
  EXPECT_EQ(d["asset"]["extras"]["file_up_axis"], "+y");
  EXPECT_EQ(d["asset"]["extras"]["metres_per_file_unit"], 0.0254 / 0.45);
}

// Replays the animation from the document alone (node rest TRS, channels at each frame's key) and
// compares the joints' world positions with s·A·forward_kinematics.
void expect_replay_matches_fk(const motion::Motion& m, const GltfOptions& opt, double scale,
                              const Eigen::Matrix3d& axes) {
  const Glb g = split_glb(format_gltf(m, GltfContainer::Glb, opt));
  const json& d = g.doc;
  const int nj = m.joints();
  std::vector<std::vector<float>> tr(static_cast<size_t>(nj)), rot(static_cast<size_t>(nj));
  for (const json& ch : d["animations"][0]["channels"]) {
    const int node = ch["target"]["node"].get<int>();
    const int out = d["animations"][0]["samplers"][ch["sampler"].get<int>()]["output"].get<int>();
    (ch["target"]["path"] == "translation" ? tr : rot)[static_cast<size_t>(node)] = floats(g, out);
  }
  const Eigen::MatrixXd fk = motion::forward_kinematics(m);
  const double height = scale * m.skeleton.rest_extent();
  double worst = 0.0;
  for (int f = 0; f < m.frames(); ++f) {
    std::vector<Eigen::Vector3d> p(static_cast<size_t>(nj));
    std::vector<Eigen::Quaterniond> q(static_cast<size_t>(nj));
    for (int j = 0; j < nj; ++j) {
      const auto& t = tr[static_cast<size_t>(j)];
      const auto& r = rot[static_cast<size_t>(j)];
      const Eigen::Vector3d local = t.empty()
                                        ? vec3(d["nodes"][j]["translation"])
                                        : Eigen::Vector3d(t[3 * f], t[3 * f + 1], t[3 * f + 2]);
      const Eigen::Quaterniond lr =
          r.empty() ? Eigen::Quaterniond::Identity()
                    : Eigen::Quaterniond(r[4 * f + 3], r[4 * f], r[4 * f + 1], r[4 * f + 2]);
      const int parent = m.skeleton.joints[static_cast<size_t>(j)].parent;
      if (parent < 0) {
        p[0] = local;
        q[0] = lr;
      } else {
        p[static_cast<size_t>(j)] =
            p[static_cast<size_t>(parent)] + q[static_cast<size_t>(parent)] * local;
        q[static_cast<size_t>(j)] = q[static_cast<size_t>(parent)] * lr;
      }
      const Eigen::Vector3d expected = scale * (axes * fk.block<1, 3>(f, 3 * j).transpose());
      worst = std::max(worst, (p[static_cast<size_t>(j)] - expected).norm() / height);
    }
  }
  EXPECT_LT(worst, 1e-5);
}

TEST(GltfWrite, ReplayedAnimationMatchesForwardKinematics) {
  const motion::Motion m = sample_clip();
  expect_replay_matches_fk(m, {}, 0.0254 / 0.45, Eigen::Matrix3d::Identity());
  GltfOptions forced;
  forced.scale = 0.5;
  forced.up = motion::UpAxis{2, false};
  expect_replay_matches_fk(m, forced, 0.5, gltf_axes({2, false}));
}

TEST(GltfWrite, ZUpMotionStandsOnYAndMovingJointsGetTranslation) {
  // A Z-up figure 170 cm tall whose head slides: converted to metres with Y up.
  motion::Motion m;
  m.skeleton.joints.push_back({"Hips", -1, Eigen::Vector3d(0, 0, 100), {}, std::nullopt});
  m.skeleton.joints.push_back({"Foot", 0, Eigen::Vector3d(0, 0, -100), {}, std::nullopt});
  m.skeleton.joints.push_back(
      {"Head", 0, Eigen::Vector3d(0, 0, 60), {}, Eigen::Vector3d(0, 0, 10)});
  m.fps = 25.0;
  m.resize(3);
  for (int f = 0; f < 3; ++f) {
    m.translations.block<1, 3>(f, 0) = Eigen::RowVector3d(f, 0, 100);
    m.translations.block<1, 3>(f, 6) = Eigen::RowVector3d(0, f, 60);
    m.rotation(f, 0) = Eigen::AngleAxisd(0.3 * f, Eigen::Vector3d::UnitZ());
  }
  GltfOptions o;
  o.up = motion::UpAxis{2, true};
  const Glb g = split_glb(format_gltf(m, GltfContainer::Glb, o));
  EXPECT_EQ(g.doc["asset"]["extras"]["metres_per_file_unit"], 0.01);
  EXPECT_TRUE(vec3(g.doc["nodes"][0]["translation"]).isApprox(Eigen::Vector3d(0, 1.0, 0)));
  EXPECT_TRUE(vec3(g.doc["nodes"][1]["translation"]).isApprox(Eigen::Vector3d(0, -1.0, 0)));
  EXPECT_TRUE(vec3(g.doc["nodes"][2]["translation"]).isApprox(Eigen::Vector3d(0, 0.6, 0)));
  EXPECT_EQ(g.doc["nodes"][3]["name"], "Head_end");
  int translations = 0;
  for (const json& ch : g.doc["animations"][0]["channels"])
    translations += ch["target"]["path"] == "translation";
  EXPECT_EQ(translations, 2);
  expect_replay_matches_fk(m, o, 0.01, gltf_axes({2, true}));
}

TEST(GltfWrite, GltfEmbedsTheSameBufferAsABase64DataUri) {
  const motion::Motion m = sample_clip();
  const Glb g = split_glb(format_gltf(m, GltfContainer::Glb));
  json d = json::parse(format_gltf(m, GltfContainer::Gltf));
  const std::string uri = d["buffers"][0]["uri"];
  const std::string prefix = "data:application/octet-stream;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0U);
  const std::string b64 = uri.substr(prefix.size());
  std::string decoded;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : b64) {
    if (c == '=') break;
    const char* alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    acc = (acc << 6) | static_cast<uint32_t>(std::strchr(alphabet, c) - alphabet);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      decoded.push_back(static_cast<char>((acc >> bits) & 0xFFU));
    }
  }
  EXPECT_EQ(decoded, g.bin);
  d["buffers"][0].erase("uri");
  EXPECT_EQ(d, g.doc);
}

TEST(GltfWrite, NoFramesNoAnimationOneJointNoMesh) {
  motion::Motion m;
  m.skeleton.joints.push_back({"Root", -1, Eigen::Vector3d::Zero(), {}, std::nullopt});
  m.resize(0);
  const Glb g = split_glb(format_gltf(m, GltfContainer::Glb));
  EXPECT_FALSE(g.doc.contains("animations"));
  EXPECT_FALSE(g.doc.contains("meshes"));
  EXPECT_EQ(g.doc["nodes"].size(), 1U);
}

TEST(GltfWrite, BadInputsAreRefused) {
  motion::Motion m = sample_clip();
  GltfOptions neg;
  neg.scale = -1.0;
  EXPECT_THROW(format_gltf(m, GltfContainer::Glb, neg), std::invalid_argument);
  m.fps = 0.0;
  EXPECT_THROW(format_gltf(m, GltfContainer::Glb), std::invalid_argument);
}

TEST(GltfWrite, WritesAtomicallyAndNamesTheFileOnError) {
  const motion::Motion m = sample_clip();
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "mamm_test_gltf";
  std::filesystem::create_directories(dir);
  const std::string glb = (dir / "out.glb").string();
  write_gltf(glb, m);
  EXPECT_EQ(read_file(glb), format_gltf(m, GltfContainer::Glb));
  const std::string gltf = (dir / "out.gltf").string();
  write_motion(gltf, m);
  EXPECT_EQ(read_file(gltf), format_gltf(m, GltfContainer::Gltf));

  const std::string txt = (dir / "out.txt").string();
  try {
    write_gltf(txt, m);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.file(), txt);
    EXPECT_EQ(std::string(e.what()),
              txt + ": expected a .glb or .gltf file name for a glTF output");
  }
  EXPECT_FALSE(std::filesystem::exists(txt));
  const std::string missing = (dir / "no_such_dir" / "out.glb").string();
  try {
    write_gltf(missing, m);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(e.file(), missing);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace mamm::io
