// The studio's HTTP-free core: the original motion as the page sees it, one alignment run of a
// parsed request (request.hpp) through the library's pipeline, and the result as BVH and JSON.
// The server (server.cpp), the latency benchmark (bench_studio.cpp) and the fuzz target use it.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/motion/motion.hpp"
#include "mamm/motion/up_axis.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "request.hpp"

namespace mamm::studio {

/// Bytes held by a matrix's numbers, and by a motion's translations and rotations: the estimates
/// behind the workspaces' memory bound (Original::bytes, JobQueue::bytes).
inline size_t bytes_of(const Eigen::MatrixXd& m) {
  return sizeof(double) * static_cast<size_t>(m.size());
}
inline size_t bytes_of(const motion::Motion& m) {
  return bytes_of(m.translations) + sizeof(Eigen::Quaterniond) * m.rotations.size();
}

/// The original motion as pipeline::prepare_original makes it at kFps (trim auto), with the
/// JSON of GET /api/motion. Immutable once made; jobs keep a shared_ptr to it.
struct Original {
  pipeline::PreparedOriginal prepared;  ///< name, source frames and rate, trimmed, motion, X
  std::string json;                     ///< the body of GET /api/motion
  align::QualityReference quality_ref;  ///< X's side of align::quality at the default patch

  const Eigen::MatrixXd& X() const { return prepared.X; }
  /// Bytes it holds (estimated from its matrices and texts), for the workspaces' memory bound.
  size_t bytes() const;
};

/// Parses BVH text (throws io::IoError "NAME:LINE: message") and prepares it as the CLI would
/// at kFps (io::IoError "NAME: too short ..." and the like).
std::shared_ptr<const Original> make_original(const std::string& bvh_text, const std::string& name);

/// One uploaded BVH file: its text and the name its messages use.
struct BvhFile {
  std::string name;
  std::string text;
};

/// A library original from several files (pipeline::prepare_library at kFps: each clip resampled
/// and trimmed on its own, no patch across a clip's end), in the given order; one file gives
/// make_original's. Throws io::IoError naming the file ("NAME:LINE: ...", or the first file whose
/// skeleton differs and the joint: "B.bvh: ... joint 3 ...") and BadRequest for an empty list.
std::shared_ptr<const Original> make_library(const std::vector<BvhFile>& files);

/// Joint positions of every frame as JSON: {"fps", "frame_count", "joints": {"names", "parents"},
/// "end_sites": {"parents"}, "frames": [[x0, y0, z0, x1, ...], ...]} with joints then end sites
/// (file units, rounded to 1e-4).
nlohmann::json positions_json(const motion::Motion& m);

/// One finished alignment: the texts the server answers with.
struct AlignOutput {
  std::string bvh;  ///< result.bvh
  /// The output motion and its up axis, for result.glb / result.gltf (io::format_gltf, made when
  /// asked for: as `mamm align --out X.glb` writes it).
  std::shared_ptr<const motion::Motion> motion;
  motion::UpAxis up;
  std::string json;  ///< result.json (see docs/studio.md)
  int frames = 0;
  double seconds = 0.0;
  bool warm_started = false;  ///< align::realign started from a previous plan
  /// Full-length runs only: the final plan (#patches_y by #patches_x) and the control it was
  /// aligned to (#frames_y by #dims), what the next edit's warm start needs.
  Eigen::MatrixXd plan, control;
};

/// Runs one alignment of `request` and encodes its result: `final` runs request.options through
/// pipeline::run_alignment (the CLI's path; with `warm`, align::realign from it), otherwise the
/// preview (pipeline::run_preview with request.preview). Returns false when the progress callback
/// cancelled it; throws std::runtime_error with the library's message when the alignment failed.
bool run_alignment(const Original& original, const AlignRequest& request, bool final,
                   const align::ProgressCallback& progress, AlignOutput& out,
                   const align::WarmStart* warm = nullptr);

}  // namespace mamm::studio
