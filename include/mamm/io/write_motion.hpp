// Writing a motion in the format its file name asks for (BVH or glTF 2.0).
#pragma once

#include <string>

#include "mamm/io/write_gltf.hpp"
#include "mamm/motion/motion.hpp"

namespace mamm::io {

/// Writes `motion` to `path` atomically in the format of the path's extension: glTF 2.0 for
/// ".glb" / ".gltf" (write_gltf with `gltf`), BVH for any other name (write_bvh). Throws IoError
/// naming the path when it cannot be written. `threads`: for formatting a BVH (the same bytes for
/// any count).
void write_motion(const std::string& path, const motion::Motion& motion,
                  const GltfOptions& gltf = {}, int threads = 1);

}  // namespace mamm::io
