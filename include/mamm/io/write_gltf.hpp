// glTF 2.0 writer: a motion as a skinned armature with one animation, for Blender, three.js and
// game engines.
#pragma once

#include <optional>
#include <string>

#include "mamm/motion/motion.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::io {

/// How write_gltf / format_gltf convert the motion into glTF's frame (metres, +Y up, right-handed).
struct GltfOptions {
  /// Metres per file unit; 0 picks one with gltf_unit_scale. Default: 0.
  double scale = 0.0;
  /// The motion's up axis; nullopt guesses it (motion::guess_up_axis: CMU files are Y-up, Blender
  /// exports Z-up; +Y for a motion without frames). Default: nullopt.
  std::optional<motion::UpAxis> up;
};

/// The container: a binary .glb (one JSON chunk and one BIN chunk) or a .gltf JSON file whose one
/// buffer is embedded as a base64 `data:` URI (so it stays one file, written atomically).
enum class GltfContainer { Glb, Gltf };

/// The metres per file unit that options.scale = 0 stands for: of the units metre (1), centimetre
/// (0.01), millimetre (0.001), inch (0.0254) and the CMU ASF unit (0.0254 / 0.45 m, the unit of
/// the cgspeed CMU conversions), the one that makes the rest pose's extent
/// (Skeleton::rest_extent) closest to a 1.7 m human, by ratio. A 170-unit skeleton is read as
/// centimetres, 67 units as inches, 30 units as ASF units, 1.7 as metres.
double gltf_unit_scale(const motion::Skeleton& skeleton);

/// The rotation (a signed axis permutation, determinant +1) that takes the motion's axes to
/// glTF's: `up` to +Y. +Y up: identity; +Z up (Blender): (x, y, z) -> (x, z, -y); -Z up:
/// (x, y, z) -> (x, -z, y); -Y up: (x, y, z) -> (x, -y, -z); +X up: (x, y, z) -> (-y, x, z);
/// -X up: (x, y, z) -> (y, -x, z).
Eigen::Matrix3d gltf_axes(const motion::UpAxis& up);

/// The glTF asset for a motion. With s = the scale and A = gltf_axes(up), every position p (file
/// units) becomes s·A·p (metres) and every rotation R becomes A·R·Aᵀ, so the world positions of
/// the joints are s·A times those of motion::forward_kinematics.
/// Contents:
/// - nodes 0..#joints-1: the joints in Skeleton order, named as in the file, each a child of its
///   parent's node, with the converted OFFSET as its rest translation and no rest rotation; then
///   one node per End Site ("<joint>_end", a child of its joint); then the mesh node (a root).
/// - one skin over the joint and End Site nodes (inverseBindMatrices of the rest pose, skeleton =
///   the root joint's node).
/// - one mesh: per bone (joint to child joint or End Site, when longer than 1e-6 of the rest
///   extent) an octahedron as wide as 1/6 of its length (at most 1/12 of the rest extent), flat
///   normals, every vertex weighted 1.0 to the bone's parent joint; one grey material.
/// - one animation "motion" (when there is at least one frame): input times f / fps (seconds),
///   LINEAR samplers; a translation channel for the root and for every joint whose translation
///   differs from its OFFSET in any frame, a rotation channel (unit quaternions, each on the
///   side of the previous frame's) for the root and for every joint that rotates in any frame.
/// Floats are 32-bit. Throws std::invalid_argument when options.scale is negative or not finite,
/// or the skeleton is invalid (Skeleton::validate).
std::string format_gltf(const motion::Motion& motion, GltfContainer container,
                        const GltfOptions& options = {});

/// The container a path asks for by its extension (case-insensitive): ".glb" or ".gltf";
/// nullopt for any other.
std::optional<GltfContainer> gltf_container_for(const std::string& path);

/// Writes format_gltf(motion, gltf_container_for(path), options) to `path` through a temporary
/// file and a rename (write_file_atomically). Throws IoError naming the path when its extension is
/// neither .glb nor .gltf or when it cannot be written.
void write_gltf(const std::string& path, const motion::Motion& motion,
                const GltfOptions& options = {});

}  // namespace mamm::io
