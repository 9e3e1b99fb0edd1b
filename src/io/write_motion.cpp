#include "mamm/io/write_motion.hpp"

#include "mamm/io/write_bvh.hpp"

namespace mamm::io {

void write_motion(const std::string& path, const motion::Motion& motion, const GltfOptions& gltf,
                  int threads) {
  if (gltf_container_for(path)) {
    write_gltf(path, motion, gltf);
  } else {
    write_bvh(path, motion, threads);
  }
}

}  // namespace mamm::io
