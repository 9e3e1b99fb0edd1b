// control::load_sketch on arbitrary bytes, as its two steps: read_sketch (JSON points/strokes, CSV
// x,y[,t], SVG <path>/<polyline>) then sketch_to_sequence with the defaults, exactly as load_sketch
// calls them. Each must return (strokes; a finite 2-column sequence) or throw io::IoError. The
// scratch file has no telling extension, so the content picks the format as it does for an unknown
// name ('<' SVG, '{' JSON, else CSV).
#include <string_view>

#include "fuzz_util.hpp"
#include "mamm/control/load.hpp"
#include "mamm/control/sketch.hpp"

using namespace mamm;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fuzz::ScratchFile file("sketch", ".sketch");
  const std::string& path = file.write(data, size);
  std::vector<control::Stroke> strokes;
  if (!fuzz::expect_success_or_io_error([&] { strokes = control::read_sketch(path); })) return 0;
  long long points = 0;
  for (const control::Stroke& s : strokes) points += s.rows();
  if (points < 1 || points > 1000000)
    fuzz::fail("read_sketch returned " + std::to_string(points) + " points");
  const control::SketchOptions options;
  // load_sketch's own test for arc-length timing on a file without the .svg extension.
  const bool svg = std::string_view(reinterpret_cast<const char*>(data), size).find('<') < 8;
  control::Sequence s;
  if (!fuzz::expect_success_or_io_error(
          [&] { s = control::sketch_to_sequence(strokes, options, svg, path); }))
    return 0;
  if (s.values.rows() < 1 || s.values.cols() != 2)
    fuzz::fail("sketch_to_sequence returned a bad shape");
  if (s.values.rows() > control::kMaxControlFrames)
    fuzz::fail("sketch_to_sequence exceeded kMaxControlFrames");
  if (!s.values.allFinite()) fuzz::fail("sketch_to_sequence returned a value that is not finite");
  return 0;
}
