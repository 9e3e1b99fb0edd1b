// Everything one alignment run is configured by, from the files to the output, and the one table
// that names, parses, documents and reports each option. The CLI (--alpha 0.5), the Python module
// (alpha=0.5) and the studio ({"options": {"alpha": 0.5}}) all set options through set_option and
// print them through options_json, so the three accept the same values and report the same keys.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "mamm/align/align_options.hpp"
#include "mamm/control/load.hpp"
#include "mamm/motion/up_axis.hpp"

namespace mamm::pipeline {

/// A span of seconds [start, end) of a sequence, 0 <= start < end.
struct SecondsRange {
  double start = 0.0;
  double end = 0.0;
};

/// Settings of one run: the alignment itself (align::AlignOptions) plus how the original and the
/// control are brought to the working rate. Every default is the one --help, the studio's
/// /api/defaults, mamm.ALIGN_DEFAULTS and the report print.
struct RunOptions {
  /// The alignment's weights and schedule. Defaults: align::AlignOptions's.
  align::AlignOptions align;
  /// Working rate of the original, the control and the output, frames per second, 1 to 1000.
  /// Default: 30.
  double fps = 30.0;
  /// Leading frames of the original to drop (at the working rate): -1 detects outliers such as a
  /// T-pose (motion::leading_outliers), 0 keeps every frame. Default: -1 (auto).
  int trim = -1;
  /// Seconds of the original to use (on its own clock, before trimming). Default: all of it.
  std::optional<SecondsRange> range;
  /// The control's kind; nullopt infers it from the file (control::infer_kind). Default: nullopt.
  std::optional<control::Kind> control_type;
  /// Rate of a control file that states none (CSV, labels, untimed sketch points); nullopt: the
  /// working rate. Default: nullopt.
  std::optional<double> control_fps;
  /// Sketches: Gaussian smoothing in frames at the working rate, 0 to 1000. Default: 2.
  double sigma = 2.0;
  /// Audio: standardise each MFCC coefficient. Default: false.
  bool standardize = false;
  /// Seconds of the control to use (audio: only they are decoded). Default: all of it.
  std::optional<SecondsRange> control_range;
  /// Stretch the control to this many seconds, 0.1 to 36000. Default: nullopt (its own length).
  std::optional<double> seconds;
  /// The original's up axis; nullopt reads it from the file (motion::guess_up_axis: CMU files are
  /// Y-up, Blender exports Z-up). Default: nullopt.
  std::optional<motion::UpAxis> up;
  /// Feet planted in the original frames the plan blends into an output frame stay planted there
  /// (motion::foot_lock, a two-bone IK per leg). Default: true.
  bool foot_lock = true;
  /// With the foot lock, the root travels as far as the planted feet take it before the legs are
  /// locked (motion::FootLockOptions::carry_root, motion::RootCarrier). Default: true.
  bool carry_root = true;
  /// With the foot lock, a foot that stays on the floor while the root travels and the foot does
  /// not move under the body counts as planted (motion::FootLockOptions::glide,
  /// motion::GlideContacts): a blend frozen in mid-step stands instead of sliding. Off for an
  /// original that slides on purpose (skating). Default: true.
  bool plant_glides = true;
  /// No output frame's joints move faster than this many times the original's fastest step
  /// (motion::limit_pose_speed on PreparedOriginal::largest_step; pops count frames past 1.5x):
  /// where the blend sweeps through poses faster, the pose falls behind it and catches up. 0 to
  /// 10; 0 turns the limit off. Default: 1.2.
  double speed_limit = 1.2;

  /// How control::load reads the control under these options.
  control::LoadOptions load_options() const;
  /// Empty when every member is in range, else one message per bad member joined by "; ".
  std::string validate() const;
};

/// A value that set_option refused: key() is the option's name, detail() what was expected
/// ("expected a number from 0 to 1, got 3"); what() is "KEY: DETAIL". Front ends re-word the key
/// as their users know it ("option '--alpha'", "options.alpha", "alpha").
class OptionError : public std::invalid_argument {
 public:
  OptionError(std::string key, std::string detail);
  const std::string& key() const { return key_; }
  const std::string& detail() const { return detail_; }

 private:
  std::string key_, detail_;
};

/// One option of the table.
struct OptionInfo {
  std::string key;  ///< the name in every front end and report ("alpha", "control_fps")
  std::string
      value_name;    ///< what a value looks like in --help ("A", "fast|exact"); empty: a switch
  std::string help;  ///< one line, ending with the default
};

/// Every option set_option knows, in the order --help lists them.
const std::vector<OptionInfo>& option_table();

/// Sets option `key` from `value`: a JSON number, boolean or string as the option takes, or a
/// string spelling one (the CLI passes its words as strings: "0.5", "inf", "true"). Range rules
/// are the table's, the same in every front end. Throws OptionError (an unknown key too).
void set_option(RunOptions& options, std::string_view key, const nlohmann::json& value);

/// Every option as the report prints it (keys of option_table()): lambda as "inf" when balanced,
/// precision and threads as resolved for the run ("single", 2), trim "auto"/"none"/a count,
/// ranges as "S0:S1", unset optional values as null. With `resolved` false, precision and threads
/// as given ("auto", 0): the defaults' form.
nlohmann::json options_json(const RunOptions& options, bool resolved = true);

/// "S0:S1" in seconds with 0 <= S0 < S1 < infinity; nullopt otherwise.
std::optional<SecondsRange> parse_seconds_range(std::string_view text);
/// "S0:S1" with 12 significant digits each (the report's form; parse_seconds_range reads it).
std::string to_string(const SecondsRange& range);

}  // namespace mamm::pipeline
