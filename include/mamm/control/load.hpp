// Control loaders for the numeric kinds. Each throws io::IoError ("FILE:LINE: what was wrong")
// on bad input and returns the sequence at its own rate; resample it to the working rate.
#pragma once

#include <string>
#include <string_view>

#include "mamm/control/sequence.hpp"

namespace mamm::control {

/// Most frames a control may hold (about 9 hours at 30 fps); larger inputs are refused.
inline constexpr long long kMaxControlFrames = 1000000;

/// Waveform: a CSV/text file of one number per line (blank lines and '#' comments skipped; an
/// optional first line that is not a number is taken as a header), at `csv_fps`; or JSON
/// {"fps": F, "values": [v0, v1, ...]} (fps optional, default csv_fps). One dimension.
Sequence load_wave(const std::string& path, double csv_fps);

/// Labels: segments "walk:60 jump:30 walk:60" (counts in frames at `fps`, or seconds with an 's'
/// suffix: "jump:1.5s"; whitespace or newlines between segments), or one label per line (one
/// line per frame). One-hot, one dimension per distinct label in order of first appearance.
Sequence load_labels(const std::string& path, double fps);

/// Generic matrix: CSV (commas, or whitespace), one frame per row, every row the same width.
Sequence load_matrix(const std::string& path, double fps);

/// Another motion: a BVH of any skeleton, encoded with the same features as the original
/// (ALGORITHM.md §1) at the file's own rate.
Sequence load_motion(const std::string& path);

/// Control kinds by name: "wave", "labels", "matrix", "motion".
enum class Kind { Wave, Labels, Matrix, Motion };

/// The kind named `name` ("wave", "labels", "matrix", "motion"); throws std::invalid_argument.
Kind parse_kind(const std::string& name);

/// The kind implied by a file's extension: .bvh motion, .txt/.labels labels, .json wave, .csv wave
/// when every row has one value else matrix. Throws io::IoError when it cannot tell.
Kind infer_kind(const std::string& path);

/// The 1-based line holding byte offset `byte` of `text` (for JSON parse errors).
int json_error_line(std::string_view text, size_t byte);

/// Loads a control of the given kind (see the loaders above); `fps` is the rate of files that do not
/// state one (CSV, labels).
Sequence load(const std::string& path, Kind kind, double fps);

}  // namespace mamm::control
