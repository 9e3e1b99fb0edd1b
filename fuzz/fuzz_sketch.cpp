// control::load_sketch on arbitrary bytes, as its two steps: read_sketch (JSON points/strokes, CSV
// x,y[,t], SVG <path>/<polyline>) then sketch_to_sequence with the defaults, exactly as load_sketch
// calls them. Each must return (strokes; a finite 2-column sequence) or throw io::IoError. The
// scratch file has no telling extension, so the content picks the format as it does for an unknown
// name ('<' SVG, '{' JSON, else CSV).
#include <cmath>
#include <string_view>

#include "fuzz_util.hpp"
#include "mamm/control/load.hpp"
#include "mamm/control/sketch.hpp"

using namespace mamm;

namespace {

// KNOWN BUG (docs/robustness.md, "Found by fuzzing" 2): sketch_to_sequence converts
// duration * fps to int before comparing it with the control limit, which is undefined behaviour
// (UBSan: "inf is outside the range of representable values of type 'int'") when the timestamps
// span more than about 7e7 s or the coordinates are so large that the arc length overflows. Until it
// checks the double first, inputs that reach it are not passed on.
bool reaches_known_cast_bug(const std::vector<control::Stroke>& strokes, const control::SketchOptions& o) {
  double t_first = NAN, t_last = NAN;
  for (const control::Stroke& s : strokes) {
    for (Eigen::Index i = 0; i < s.rows(); ++i) {
      if (!(std::abs(s(i, 0)) < 1e150) || !(std::abs(s(i, 1)) < 1e150)) return true;
      if (std::isnan(t_first)) t_first = s(i, 2);
      t_last = s(i, 2);
    }
  }
  return !std::isnan(t_first) && !((t_last - t_first) * o.fps < 1e9);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fuzz::ScratchFile file("sketch", ".sketch");
  const std::string& path = file.write(data, size);
  std::vector<control::Stroke> strokes;
  if (!fuzz::expect_success_or_io_error([&] { strokes = control::read_sketch(path); })) return 0;
  long long points = 0;
  for (const control::Stroke& s : strokes) points += s.rows();
  if (points < 1 || points > 1000000) fuzz::fail("read_sketch returned " + std::to_string(points) + " points");
  const control::SketchOptions options;
  if (reaches_known_cast_bug(strokes, options)) return 0;
  // load_sketch's own test for arc-length timing on a file without the .svg extension.
  const bool svg = std::string_view(reinterpret_cast<const char*>(data), size).find('<') < 8;
  control::Sequence s;
  if (!fuzz::expect_success_or_io_error([&] { s = control::sketch_to_sequence(strokes, options, svg, path); })) return 0;
  if (s.values.rows() < 1 || s.values.cols() != 2) fuzz::fail("sketch_to_sequence returned a bad shape");
  if (s.values.rows() > control::kMaxControlFrames) fuzz::fail("sketch_to_sequence exceeded kMaxControlFrames");
  if (!s.values.allFinite()) fuzz::fail("sketch_to_sequence returned a value that is not finite");
  return 0;
}
