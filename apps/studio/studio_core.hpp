// The studio's HTTP-free core: the original motion as the page sees it, align requests parsed
// from JSON (errors name the field), one alignment run, and the result as BVH and JSON.
// The server (server.cpp) and the latency benchmark (bench_studio.cpp) both use it.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/control/sequence.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/motion.hpp"

namespace mamm::studio {

/// The working rate of every motion, control and output in the studio (frames per second).
inline constexpr double kFps = 30.0;
/// Largest request body the server accepts, in bytes (413 beyond).
inline constexpr size_t kMaxBodyBytes = 8u << 20;  // 8 MiB
/// Most frames a control may have at the working rate (10 minutes).
inline constexpr int kMaxControlFrames = 18000;
/// Most points a sketch may have.
inline constexpr size_t kMaxSketchPoints = 200000;

/// A request the client got wrong: answered 400 with this message (it names the field).
class BadRequest : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The original motion, at the working rate without leading outlier frames (a T-pose), with its
/// features and the JSON of GET /api/motion. Immutable once made; jobs keep a shared_ptr to it.
struct Original {
  std::string name;         ///< file name or "upload"
  int source_frames = 0;    ///< frames of the file as read
  double source_fps = 0.0;  ///< the file's own rate
  int trimmed = 0;          ///< leading frames dropped at the working rate
  motion::Motion motion;    ///< working motion (kFps, trimmed)
  motion::FeatureLayout layout;
  Eigen::MatrixXd X;  ///< #frames by C features of `motion`
  std::string json;   ///< the body of GET /api/motion
  align::QualityReference quality_ref;  ///< X's side of align::quality at the default patch
};

/// Parses BVH text (throws io::IoError "NAME:LINE: message"), resamples it to kFps, drops leading
/// outliers and checks it is long enough for the default patch (io::IoError "NAME: ...").
std::shared_ptr<const Original> make_original(const std::string& bvh_text, const std::string& name);

/// Joint positions of every frame as JSON: {"fps", "frame_count", "joints": {"names", "parents"},
/// "end_sites": {"parents"}, "frames": [[x0, y0, z0, x1, ...], ...]} with joints then end sites
/// (file units, rounded to 1e-4).
nlohmann::json positions_json(const motion::Motion& m);

/// Everything one POST /api/align asks for, checked against the original.
struct AlignRequest {
  std::string control_type;        ///< "sketch", "wave" or "labels"
  control::Sequence control;       ///< at kFps, stretched when options.seconds is given
  align::AlignOptions options;     ///< the full (refining) schedule
  align::Constraints constraints;  ///< frames at the working rate
  /// Run a light preview schedule first and publish its result, then the full schedule.
  bool refine = false;
  /// Start from the previous finished alignment's plan when it fits (same original, control type
  /// and width, patch and loop): align::realign at full length instead of the whole schedule.
  /// Off by default, so that a scripted client's result never depends on earlier requests; the
  /// page asks for it on every edit.
  bool warm = false;
  align::AlignOptions preview;  ///< the preview's schedule (used when refine)
};

/// Parses and validates the JSON body of POST /api/align (format in docs/studio.md). Throws
/// BadRequest naming the field ("options.alpha: expected a number from 0 to 1, got 3").
AlignRequest parse_align_request(const nlohmann::json& body, const Original& original);

/// A candidate soft keyframe: where the plan is least certain.
struct Suggestion {
  int control_frame = 0;  ///< output frame
  int frame = 0;          ///< original frame the plan row favours most
  double entropy = 0.0;   ///< of the normalised plan row (nats)
};

/// Up to `count` output frames whose plan rows have the highest entropy, at least one patch
/// apart. plan is #patches_y by #patches_x (rows = output patches).
std::vector<Suggestion> suggest_keyframes(const Eigen::MatrixXd& plan, int frames_y, int frames_x,
                                          const align::AlignOptions& options, int count = 3);

/// One finished alignment: the texts the server answers with.
struct AlignOutput {
  std::string bvh;   ///< result.bvh
  std::string json;  ///< result.json (see docs/studio.md)
  int frames = 0;
  double seconds = 0.0;
  bool warm_started = false;  ///< align::realign started from a previous plan
  /// Full-length runs only: the final plan (#patches_y by #patches_x) and the control it was
  /// aligned to (#frames_y by #dims), what the next edit's warm start needs.
  Eigen::MatrixXd plan, control;
};

/// Runs one alignment of `request.control` with `options` and encodes its result. Returns false
/// when the progress callback cancelled it; throws std::runtime_error with the library's message
/// when the alignment failed. `final` is written into the JSON (false for a preview). With `warm`
/// (final runs only), align::realign continues from it instead of the whole schedule.
bool run_alignment(const Original& original, const AlignRequest& request,
                   const align::AlignOptions& options, bool final,
                   const align::ProgressCallback& progress, AlignOutput& out,
                   const align::WarmStart* warm = nullptr);

/// The preview's schedule for the full options: the same weights on sequences 3x shorter
/// (the library's coarse stages), 2 stages of 4 rounds, then upsampled.
align::AlignOptions preview_options(const align::AlignOptions& full);

}  // namespace mamm::studio
