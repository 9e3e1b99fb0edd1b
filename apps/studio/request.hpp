// The studio's POST /api/align body, parsed and checked against the original: the control (a
// sketch, a waveform or labels given inline), the options (the library's table, a subset) and the
// keyframes (the library's reader, with the studio's legacy field names). Errors name the field.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "mamm/align/align_options.hpp"
#include "mamm/align/constraints.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::studio {

struct Original;

/// The working rate of every motion, control and output in the studio (frames per second).
inline constexpr double kFps = 30.0;
/// Largest request body the server accepts, in bytes (413 beyond).
inline constexpr size_t kMaxBodyBytes = 8u << 20;  // 8 MiB
/// Most frames a request's control may have at the working rate (10 minutes): a server limit,
/// far below the library's control::kMaxControlFrames.
inline constexpr int kMaxRequestControlFrames = 18000;
/// Most points a sketch may have.
inline constexpr size_t kMaxSketchPoints = 200000;

/// A request the client got wrong: answered 400 with this message (it names the field).
class BadRequest : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Everything one POST /api/align asks for, checked against the original.
struct AlignRequest {
  std::string control_type;           ///< "sketch", "wave" or "labels"
  pipeline::PreparedControl control;  ///< at kFps, stretched when options.seconds is given
  pipeline::RunOptions options;       ///< the full (refining) run: fps kFps, trim auto
  align::Constraints constraints;     ///< frames at the working rate
  /// Run a light preview schedule first and publish its result, then the full schedule.
  bool refine = false;
  /// Start from the previous finished alignment's plan when it fits (same original, control type
  /// and width, patch and loop): align::realign at full length instead of the whole schedule.
  /// Off by default, so that a scripted client's result never depends on earlier requests; the
  /// page asks for it on every edit.
  bool warm = false;
  align::AlignOptions
      preview;  ///< the preview's schedule (pipeline::preview_options; used when refine)
};

/// Parses and validates the JSON body of POST /api/align (format in docs/studio.md). Throws
/// BadRequest naming the field ("options.alpha: expected a number from 0 to 1, got 3").
AlignRequest parse_align_request(const nlohmann::json& body, const Original& original);

}  // namespace mamm::studio
