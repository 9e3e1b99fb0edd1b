#include "mamm/io/write_gltf.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::io {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the glTF buffer is written by copying floats: little-endian hosts only");

using json = nlohmann::ordered_json;
using motion::Motion;
using motion::Skeleton;

// glTF enums (the spec's numeric values).
constexpr int kFloat = 5126;
constexpr int kUnsignedByte = 5121;
constexpr int kUnsignedShort = 5123;
constexpr int kArrayBuffer = 34962;
constexpr double kHumanHeightM = 1.7;

// The binary buffer and the JSON arrays that describe it.
class Builder {
 public:
  json buffer_views = json::array();
  json accessors = json::array();
  std::string bin;

  // Appends `bytes` as one buffer view (4-byte aligned) and returns its index.
  int add_view(const void* bytes, size_t size, std::optional<int> target) {
    while (bin.size() % 4 != 0) bin.push_back('\0');
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", size}};
    if (target) v["target"] = *target;
    bin.append(static_cast<const char*>(bytes), size);
    buffer_views.push_back(v);
    return static_cast<int>(buffer_views.size()) - 1;
  }

  // A float accessor of `count` elements of `width` components ("SCALAR", "VEC3", ...), with
  // min/max when asked (computed from the stored 32-bit values, as the spec compares them).
  int add_floats(const std::vector<float>& values, int width, const char* type, bool min_max,
                 std::optional<int> target = std::nullopt) {
    const size_t count = values.size() / static_cast<size_t>(width);
    json a = {{"bufferView", add_view(values.data(), values.size() * sizeof(float), target)},
              {"componentType", kFloat},
              {"count", count},
              {"type", type}};
    if (min_max) {
      std::vector<double> lo(static_cast<size_t>(width), std::numeric_limits<double>::infinity());
      std::vector<double> hi(static_cast<size_t>(width), -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < values.size(); ++i) {
        const size_t c = i % static_cast<size_t>(width);
        lo[c] = std::min(lo[c], static_cast<double>(values[i]));
        hi[c] = std::max(hi[c], static_cast<double>(values[i]));
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors.push_back(a);
    return static_cast<int>(accessors.size()) - 1;
  }

  // A VEC4 accessor of unsigned joint indices (bytes when they fit, else shorts).
  int add_joint_indices(const std::vector<int>& joint_of_vertex, int joint_count) {
    const size_t n = joint_of_vertex.size();
    int view = 0;
    int type = kUnsignedByte;
    if (joint_count <= 256) {
      std::vector<uint8_t> v(4 * n, 0);
      for (size_t i = 0; i < n; ++i) v[4 * i] = static_cast<uint8_t>(joint_of_vertex[i]);
      view = add_view(v.data(), v.size(), kArrayBuffer);
    } else {
      std::vector<uint16_t> v(4 * n, 0);
      for (size_t i = 0; i < n; ++i) v[4 * i] = static_cast<uint16_t>(joint_of_vertex[i]);
      view = add_view(v.data(), v.size() * sizeof(uint16_t), kArrayBuffer);
      type = kUnsignedShort;
    }
    accessors.push_back(
        {{"bufferView", view}, {"componentType", type}, {"count", n}, {"type", "VEC4"}});
    return static_cast<int>(accessors.size()) - 1;
  }
};

void push3(std::vector<float>& out, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) out.push_back(static_cast<float>(v[i]));
}

// Appends one octahedral bone from `head` to `tail` (metres), 24 vertices (8 flat triangles,
// counter-clockwise seen from outside), every vertex bound to `joint`.
void add_bone(const Eigen::Vector3d& head, const Eigen::Vector3d& tail, double extent, int joint,
              std::vector<float>& positions, std::vector<float>& normals,
              std::vector<int>& joint_of_vertex) {
  const Eigen::Vector3d d = tail - head;
  const double length = d.norm();
  const double radius = 0.5 * std::min(length / 6.0, extent / 12.0);
  const Eigen::Vector3d axis = d / length;
  // Any unit vector not parallel to the bone, then two perpendiculars.
  const Eigen::Vector3d helper =
      std::abs(axis.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = axis.cross(helper).normalized();
  const Eigen::Vector3d v = axis.cross(u);
  const Eigen::Vector3d mid = head + 0.2 * d;
  const std::array<Eigen::Vector3d, 4> ring = {mid + radius * u, mid + radius * v, mid - radius * u,
                                               mid - radius * v};
  auto triangle = [&](const Eigen::Vector3d& a, Eigen::Vector3d b, Eigen::Vector3d c) {
    Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.dot((a + b + c) / 3.0 - mid) < 0.0) {  // facing inward: flip the winding
      std::swap(b, c);
      n = -n;
    }
    n.normalize();
    for (const Eigen::Vector3d* p : std::array<const Eigen::Vector3d*, 3>{&a, &b, &c}) {
      push3(positions, *p);
      push3(normals, n);
      joint_of_vertex.push_back(joint);
    }
  };
  for (size_t i = 0; i < 4; ++i) {
    triangle(head, ring[i], ring[(i + 1) % 4]);
    triangle(tail, ring[i], ring[(i + 1) % 4]);
  }
}

std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t n = std::min<size_t>(3, bytes.size() - i);
    uint32_t chunk = 0;
    for (size_t k = 0; k < 3; ++k) {
      chunk <<= 8;
      if (k < n) chunk |= static_cast<unsigned char>(bytes[i + k]);
    }
    for (size_t k = 0; k < 4; ++k) {
      out.push_back(k <= n ? kAlphabet[(chunk >> (18 - 6 * k)) & 63U] : '=');
    }
  }
  return out;
}

void append_u32(std::string& out, uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);
  out.append(b, 4);
}

std::string up_name(const motion::UpAxis& up) {
  return std::string(up.positive ? "+" : "-") + static_cast<char>('x' + up.axis);
}

}  // namespace

double gltf_unit_scale(const Skeleton& skeleton) {
  const double extent = skeleton.rest_extent();
  double best = 1.0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (double unit : {1.0, 0.01, 0.001, 0.0254, 0.0254 / 0.45}) {
    const double distance = std::abs(std::log(extent * unit / kHumanHeightM));
    if (distance < best_distance) {
      best_distance = distance;
      best = unit;
    }
  }
  return best;
}

Eigen::Matrix3d gltf_axes(const motion::UpAxis& up) {
  Eigen::Matrix3d a;
  const double s = up.positive ? 1.0 : -1.0;
  switch (up.axis) {
    case 0:  // ±X up: (x, y, z) -> (-s y, s x, z)
      a << 0, -s, 0, s, 0, 0, 0, 0, 1;
      break;
    case 2:  // ±Z up: (x, y, z) -> (x, s z, -s y)
      a << 1, 0, 0, 0, 0, s, 0, -s, 0;
      break;
    default:  // ±Y up: (x, y, z) -> (x, s y, s z)
      a << 1, 0, 0, 0, s, 0, 0, 0, s;
      break;
  }
  return a;
}

std::optional<GltfContainer> gltf_container_for(const std::string& path) {
  std::string lower = path;
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  auto ends_with = [&](const std::string& e) {
    return lower.size() >= e.size() && lower.compare(lower.size() - e.size(), e.size(), e) == 0;
  };
  if (ends_with(".glb")) return GltfContainer::Glb;
  if (ends_with(".gltf")) return GltfContainer::Gltf;
  return std::nullopt;
}

std::string format_gltf(const Motion& motion, GltfContainer container, const GltfOptions& options) {
  const Skeleton& sk = motion.skeleton;
  if (const std::string msg = sk.validate(); !msg.empty()) {
    throw std::invalid_argument("format_gltf: invalid skeleton: " + msg);
  }
  if (!std::isfinite(options.scale) || options.scale < 0.0) {
    throw std::invalid_argument("format_gltf: scale must be a finite number >= 0 (0 picks one)");
  }
  if (!std::isfinite(motion.fps) || motion.fps <= 0.0) {
    throw std::invalid_argument("format_gltf: fps must be a finite number > 0");
  }
  const double scale = options.scale > 0.0 ? options.scale : gltf_unit_scale(sk);
  // Without frames there is nothing to guess from: +Y.
  const motion::UpAxis up = options.up             ? *options.up
                            : motion.frames() == 0 ? motion::UpAxis{}
                                                   : motion::guess_up_axis(motion);
  const Eigen::Matrix3d axes = gltf_axes(up);
  const Eigen::Quaterniond axes_q(axes);
  auto position = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return scale * (axes * p); };
  auto rotation = [&](const Eigen::Quaterniond& q) -> Eigen::Quaterniond {
    return (axes_q * q * axes_q.conjugate()).normalized();
  };
  const int nj = sk.size();
  const double extent = scale * sk.rest_extent();

  Builder b;
  json nodes = json::array();
  // Joint nodes, then End Site nodes; rest world positions for the skin and the mesh.
  std::vector<Eigen::Vector3d> rest(static_cast<size_t>(nj));
  std::vector<json> children(static_cast<size_t>(nj), json::array());
  for (int j = 0; j < nj; ++j) {
    const motion::Joint& jt = sk.joints[static_cast<size_t>(j)];
    const Eigen::Vector3d t = position(jt.offset);
    rest[static_cast<size_t>(j)] = jt.parent < 0 ? t : Eigen::Vector3d(rest[jt.parent] + t);
    nodes.push_back({{"name", jt.name}, {"translation", {t.x(), t.y(), t.z()}}});
    if (jt.parent >= 0) children[static_cast<size_t>(jt.parent)].push_back(j);
  }
  std::vector<int> end_parent;  // the joint of each End Site node
  for (int j = 0; j < nj; ++j) {
    const motion::Joint& jt = sk.joints[static_cast<size_t>(j)];
    if (!jt.end_site) continue;
    const Eigen::Vector3d t = position(*jt.end_site);
    children[static_cast<size_t>(j)].push_back(static_cast<int>(nodes.size()));
    rest.push_back(rest[static_cast<size_t>(j)] + t);
    end_parent.push_back(j);
    nodes.push_back({{"name", jt.name + "_end"}, {"translation", {t.x(), t.y(), t.z()}}});
  }
  const int skin_joints = static_cast<int>(nodes.size());
  for (int j = 0; j < nj; ++j) {
    if (!children[static_cast<size_t>(j)].empty()) nodes[j]["children"] = children[j];
  }

  // The skin: inverse bind matrices of the rest pose (translations only; column-major).
  std::vector<float> ibm;
  for (int k = 0; k < skin_joints; ++k) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.block<3, 1>(0, 3) = -rest[static_cast<size_t>(k)];
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) ibm.push_back(static_cast<float>(m(r, c)));
  }
  json skin_joint_list = json::array();
  for (int k = 0; k < skin_joints; ++k) skin_joint_list.push_back(k);
  json skin = {{"inverseBindMatrices", b.add_floats(ibm, 16, "MAT4", false)},
               {"skeleton", 0},
               {"joints", skin_joint_list}};

  // The mesh: one octahedron per bone, bound to the bone's parent joint.
  std::vector<float> positions, normals;
  std::vector<int> joint_of_vertex;
  const double min_bone = 1e-6 * extent;
  for (int j = 1; j < nj; ++j) {
    const int p = sk.joints[static_cast<size_t>(j)].parent;
    if ((rest[j] - rest[p]).norm() > min_bone)
      add_bone(rest[p], rest[j], extent, p, positions, normals, joint_of_vertex);
  }
  for (size_t e = 0; e < end_parent.size(); ++e) {
    const int p = end_parent[e];
    const Eigen::Vector3d& tail = rest[static_cast<size_t>(nj) + e];
    if ((tail - rest[p]).norm() > min_bone)
      add_bone(rest[p], tail, extent, p, positions, normals, joint_of_vertex);
  }
  json scene_nodes = {0};
  json meshes = json::array();
  if (!joint_of_vertex.empty()) {
    std::vector<float> weights(4 * joint_of_vertex.size(), 0.0f);
    for (size_t i = 0; i < joint_of_vertex.size(); ++i) weights[4 * i] = 1.0f;
    json attributes = {{"POSITION", b.add_floats(positions, 3, "VEC3", true, kArrayBuffer)},
                       {"NORMAL", b.add_floats(normals, 3, "VEC3", false, kArrayBuffer)},
                       {"JOINTS_0", b.add_joint_indices(joint_of_vertex, skin_joints)},
                       {"WEIGHTS_0", b.add_floats(weights, 4, "VEC4", false, kArrayBuffer)}};
    meshes.push_back(
        {{"name", "bones"}, {"primitives", {{{"attributes", attributes}, {"material", 0}}}}});
    scene_nodes.push_back(static_cast<int>(nodes.size()));
    nodes.push_back({{"name", "bones"}, {"mesh", 0}, {"skin", 0}});
  }

  // The animation: the frame times, then one sampler per animated property.
  json animations = json::array();
  const int nf = motion.frames();
  if (nf > 0) {
    std::vector<float> times(static_cast<size_t>(nf));
    for (int f = 0; f < nf; ++f) times[static_cast<size_t>(f)] = static_cast<float>(f / motion.fps);
    const int input = b.add_floats(times, 1, "SCALAR", true);
    json samplers = json::array();
    json channels = json::array();
    auto add_channel = [&](int node, const char* path, const std::vector<float>& values,
                           const char* type, int width) {
      samplers.push_back({{"input", input},
                          {"interpolation", "LINEAR"},
                          {"output", b.add_floats(values, width, type, false)}});
      channels.push_back({{"sampler", static_cast<int>(samplers.size()) - 1},
                          {"target", {{"node", node}, {"path", path}}}});
    };
    for (int j = 0; j < nj; ++j) {
      const Eigen::Vector3d offset = sk.joints[static_cast<size_t>(j)].offset;
      bool moves = j == 0;
      bool turns = j == 0;
      for (int f = 0; f < nf && !(moves && turns); ++f) {
        moves = moves || motion.translation(f, j) != offset;
        turns = turns || motion.rotation(f, j).coeffs() != Eigen::Quaterniond::Identity().coeffs();
      }
      if (moves) {
        std::vector<float> values;
        for (int f = 0; f < nf; ++f) push3(values, position(motion.translation(f, j)));
        add_channel(j, "translation", values, "VEC3", 3);
      }
      if (turns) {
        std::vector<float> values;
        Eigen::Quaterniond previous = Eigen::Quaterniond::Identity();
        for (int f = 0; f < nf; ++f) {
          Eigen::Quaterniond q = rotation(motion.rotation(f, j));
          if (f > 0 && q.dot(previous) < 0.0) q.coeffs() = -q.coeffs();
          previous = q;
          for (int c = 0; c < 4; ++c)
            values.push_back(static_cast<float>(q.coeffs()[c]));  // x y z w
        }
        add_channel(j, "rotation", values, "VEC4", 4);
      }
    }
    animations.push_back({{"name", "motion"}, {"samplers", samplers}, {"channels", channels}});
  }

  while (b.bin.size() % 4 != 0) b.bin.push_back('\0');
  json doc;
  doc["asset"] = {{"version", "2.0"},
                  {"generator", "mamm"},
                  {"extras", {{"metres_per_file_unit", scale}, {"file_up_axis", up_name(up)}}}};
  doc["scene"] = 0;
  doc["scenes"] = {{{"name", "motion"}, {"nodes", scene_nodes}}};
  doc["nodes"] = nodes;
  if (!meshes.empty()) {
    doc["meshes"] = meshes;
    doc["materials"] = {{{"name", "bone"},
                         {"pbrMetallicRoughness",
                          {{"baseColorFactor", {0.7, 0.7, 0.72, 1.0}},
                           {"metallicFactor", 0.0},
                           {"roughnessFactor", 0.8}}}}};
  }
  doc["skins"] = {skin};
  if (!animations.empty()) doc["animations"] = animations;
  doc["accessors"] = b.accessors;
  doc["bufferViews"] = b.buffer_views;
  json buffer = {{"byteLength", b.bin.size()}};
  if (container == GltfContainer::Gltf) {
    buffer["uri"] = "data:application/octet-stream;base64," + base64(b.bin);
    doc["buffers"] = {buffer};
    return doc.dump(1) + "\n";
  }
  doc["buffers"] = {buffer};
  std::string text = doc.dump();
  while (text.size() % 4 != 0) text.push_back(' ');
  std::string out;
  const size_t total = 12 + 8 + text.size() + 8 + b.bin.size();
  if (total > std::numeric_limits<uint32_t>::max()) {
    throw std::invalid_argument("format_gltf: the motion is too long for a .glb (over 4 GiB)");
  }
  out.reserve(total);
  append_u32(out, 0x46546C67U);  // "glTF"
  append_u32(out, 2);
  append_u32(out, static_cast<uint32_t>(total));
  append_u32(out, static_cast<uint32_t>(text.size()));
  append_u32(out, 0x4E4F534AU);  // "JSON"
  out += text;
  append_u32(out, static_cast<uint32_t>(b.bin.size()));
  append_u32(out, 0x004E4942U);  // "BIN\0"
  out += b.bin;
  return out;
}

void write_gltf(const std::string& path, const Motion& motion, const GltfOptions& options) {
  const std::optional<GltfContainer> container = gltf_container_for(path);
  if (!container) throw IoError(path, 0, "expected a .glb or .gltf file name for a glTF output");
  write_file_atomically(path, format_gltf(motion, *container, options));
}

}  // namespace mamm::io
