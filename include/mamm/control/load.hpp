// Control loaders for the numeric kinds. Each throws io::IoError ("FILE:LINE: what was wrong")
// on bad input and returns the sequence at its own rate; resample it to the working rate.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "mamm/control/sequence.hpp"

namespace mamm::control {

/// Most frames a control may hold (about 9 hours at 30 fps); larger inputs are refused.
inline constexpr long long kMaxControlFrames = 1000000;
/// Most distinct labels a labels control may have (one one-hot dimension each).
inline constexpr int kMaxLabels = 1000;
/// Most one-hot cells (frames x distinct labels) a labels control may have (400 MB of doubles).
inline constexpr long long kMaxLabelCells = 50000000;

/// Waveform: a CSV/text file of one number per line (blank lines and '#' comments skipped; an
/// optional first line that is not a number is taken as a header), at `csv_fps`; or JSON
/// {"fps": F, "values": [v0, v1, ...]} (fps optional, default csv_fps). One dimension.
Sequence load_wave(const std::string& path, double csv_fps);

/// Labels: segments "walk:60 jump:30 walk:60" (counts in frames at `fps`, or seconds with an 's'
/// suffix: "jump:1.5s"; whitespace or newlines between segments), or one label per line (one
/// line per frame). One-hot, one dimension per distinct label in order of first appearance.
Sequence load_labels(const std::string& path, double fps);

/// parse_labels: load_labels on text already in memory (`path` names it in errors).
Sequence parse_labels(const std::string& text, const std::string& path, double fps);

/// Generic matrix: CSV (commas, or whitespace), one frame per row, every row the same width.
Sequence load_matrix(const std::string& path, double fps);

/// Another motion: a BVH of any skeleton, encoded with the same features as the original
/// (ALGORITHM.md §1) at the file's own rate; the reader's warnings in Sequence::warnings.
Sequence load_motion(const std::string& path);

/// Control kinds by name: "wave", "labels", "matrix", "motion", "sketch", "audio".
enum class Kind { Wave, Labels, Matrix, Motion, Sketch, Audio };

/// The kind named `name` ("wave", "labels", "matrix", "motion", "sketch", "audio"); throws
/// std::invalid_argument.
Kind parse_kind(const std::string& name);

/// The name parse_kind reads: "wave", "labels", ...
const char* to_string(Kind kind);

/// The kind implied by a file: .bvh motion, .txt/.labels labels, .svg sketch, .wav/.flac/.ogg/.oga
/// audio, .json sketch when it
/// has "points" or "strokes" else wave, .csv wave when every row has one value else matrix (a CSV
/// sketch needs the explicit kind). Throws io::IoError when it cannot tell.
Kind infer_kind(const std::string& path);

/// The 1-based line holding byte offset `byte` of `text` (for JSON parse errors).
int json_error_line(std::string_view text, size_t byte);

/// How `load` treats files.
struct LoadOptions {
  /// Rate of files that do not state one (CSV, labels, untimed sketch points). Default: 30.
  double fps = 30.0;
  /// Sketches: output rate. Default: 30.
  double sketch_fps = 30.0;
  /// Sketches: Gaussian smoothing, in frames at sketch_fps. Default: 2.
  double sketch_sigma = 2.0;
  /// Audio: 40 MFCC per frame at this rate (the motion's working rate). Default: 30.
  double audio_fps = 30.0;
  /// Audio: standardise each MFCC coefficient to zero mean and unit variance. Default: false.
  bool audio_standardize = false;
  /// Use only seconds [start, end) of the control (audio: only they are decoded; other kinds:
  /// the frames whose times fall in it, at the file's rate). Default: all of it.
  double start = 0.0;
  double end = std::numeric_limits<double>::infinity();
};

/// Loads a control of the given kind (see the loaders above and load_sketch).
Sequence load(const std::string& path, Kind kind, const LoadOptions& options);

/// What the aligner sees: load(), resampled to the working rate `fps` (linear; nearest for
/// labels), then stretched to round(seconds · fps) frames when `seconds` is given.
Sequence load_for_alignment(const std::string& path, Kind kind, const LoadOptions& options,
                            double fps, std::optional<double> seconds = std::nullopt);

/// load() with `fps` as the rate of files that do not state one, other options at their defaults.
inline Sequence load(const std::string& path, Kind kind, double fps) {
  LoadOptions o;
  o.fps = fps;
  return load(path, kind, o);
}

}  // namespace mamm::control
