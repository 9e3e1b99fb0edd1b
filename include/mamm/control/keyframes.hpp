// Keyframes as users give them (the keyframes file of `mamm align --keyframes`, the `keyframes`
// of mamm.align and of the studio's POST /api/align): one reader, one frame/time mapping.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/align/constraints.hpp"

namespace mamm::control {

/// One clip of a library original as keyframes name it ("clip": its name or 0-based index).
struct KeyframeClip {
  std::string name;            ///< the file name as given (also matched by its last path part)
  int first = 0;               ///< its first frame among the aligner's original frames
  int frames = 0;              ///< its frames at the working rate
  double original_fps = 30.0;  ///< its file's own rate
  int trimmed = 0;             ///< its leading frames dropped at the working rate
};

/// How the fields' frames and times map to the aligner's frames (align::Constraints counts the
/// original's frames after resampling to the working rate and trimming, and the output's frames
/// at the working rate).
struct KeyframeTiming {
  double fps = 30.0;  ///< working rate: output frames and the resampled original
  double original_fps =
      30.0;         ///< the original file's own rate ("original_frame" counts its frames)
  int trimmed = 0;  ///< leading original frames dropped at the working rate (trim + range start)
  /// The control's frames as given, before it was stretched to `output_frames` (the studio's
  /// legacy "time" field is on that clock); 0 when it was not stretched.
  int control_frames_given = 0;
  int output_frames = 0;  ///< output (= control) frames at the working rate; 0 when unknown
  /// A raw control value v ("control": a canvas point of a sketch) becomes (v - offset) * scale,
  /// as control::Sequence maps its samples (empty offset: identity).
  Eigen::RowVectorXd control_offset;
  double control_scale = 1.0;
  /// The original's clips (PreparedOriginal::clips). With more than one, every original field
  /// needs "clip" and counts that clip's file frames / seconds (its own rate and trim); the frame
  /// must lie in the clip. With one, "clip" may be given (then it is checked the same way) or
  /// left out (today's format). Empty: "clip" is refused.
  std::vector<KeyframeClip> clips;

  /// The working frame of frame `f` of the original file: round(f / original_fps * fps) - trimmed.
  int original_frame(double file_frame) const;
  /// The working frame of second `s` of the original file: round(s * fps) - trimmed.
  int original_frame_of_time(double seconds) const;
  /// The output frame of second `s` of the output: round(s * fps).
  int output_frame_of_time(double seconds) const;
  /// A raw control value through the control's own normalisation.
  Eigen::VectorXd control_value(const Eigen::VectorXd& raw) const;
};

/// Which legacy field names a reader also takes (the new names are read by both).
enum class KeyframeNames {
  /// The keyframes file's old names: "frame"/"time" (the original file's frames/seconds),
  /// "control_frame"/"control_time" (output frames/seconds), "first"/"last" (original file
  /// frames), "from_time"/"to_time" (original seconds).
  File,
  /// The studio's old names: "frame", "first", "last" (working frames of the original, as the
  /// page's timeline counts them), "control_frame" (output frames), "time" (seconds of the drawing
  /// before options.seconds stretched it), "point" and "value" (= "control").
  Studio,
};

/// A keyframe field that is wrong: what() is "FIELD: MESSAGE" ("hard[0].original_frame: expected
/// a whole number").
class KeyframeError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// Reads {"soft": [...], "hard": [...], "negative": [...]} (each optional):
///   soft:     {"output_frame": F | "output_time": S | "control": [v, ...],
///              "original_frame": F | "original_time": S, "weight": W (> 0, default 1)}
///   hard:     {"output_frame": F | "output_time": S, "original_frame": F | "original_time": S}
///   negative: {"original_frames": [F0, F1]} | {"original_times": [S0, S1]} (inclusive)
/// "original_frame(s)" count the original file's frames at its own rate, "original_time(s)" its
/// seconds; "output_frame" counts output frames at the working rate, "output_time" its seconds;
/// "control" is a raw control value (a canvas point of a sketch, a waveform level), mapped
/// through the control's normalisation. Each entry may name a clip of a library original:
/// "clip": "walk.bvh" (its file name or path as given) or 2 (0-based index); the original frame
/// then counts that clip's file (KeyframeTiming::clips), and a negative range stays in it. Legacy
/// names as `names` says. Unknown fields are refused. Range checks against the clip lengths are
/// align::Constraints::validate's. Throws KeyframeError.
align::Constraints keyframes_from_json(const nlohmann::json& root, const KeyframeTiming& timing,
                                       KeyframeNames names = KeyframeNames::File);

/// keyframes_from_json on a JSON file; throws io::IoError naming the file ("FILE:
/// hard[1].output_frame: expected a whole number", "FILE:LINE: invalid JSON ...").
align::Constraints load_keyframes(const std::string& path, const KeyframeTiming& timing);

}  // namespace mamm::control
