// control::load_sketch on arbitrary bytes, as its two steps: read_sketch (JSON points/strokes, CSV
// x,y[,t], SVG <path>/<polyline>) then sketch_to_sequence with the defaults, exactly as load_sketch
// calls them. Each must return (strokes; a finite 2-column sequence) or throw io::IoError. The
// scratch file has no telling extension, so the content picks the format as it does for an unknown
// name ('<' SVG, '{' JSON, else CSV).
#include <string_view>

#include <nlohmann/json.hpp>

#include "fuzz_util.hpp"
#include "mamm/control/load.hpp"
#include "mamm/control/sketch.hpp"

using namespace mamm;

namespace {

// KNOWN BUG (docs/robustness.md, "Found by fuzzing" 5, open): read_sketch reads
// strokes.front()(0, 2) (src/control/sketch.cpp:387) when the first JSON stroke is empty,
// {"strokes": [[], [[5, 5, 0.6]]]}: an out-of-bounds read (UBSan: reference binding to null
// pointer; a crash without sanitizers). Until it skips or refuses empty strokes, such inputs stop
// here. CSV and SVG never make empty strokes.
bool has_empty_json_stroke(const uint8_t* data, size_t size) {
  try {
    const nlohmann::json j = nlohmann::json::parse(data, data + size);
    if (!j.is_object() || !j.contains("strokes") || !j["strokes"].is_array()) return false;
    for (const auto& s : j["strokes"]) {
      if (s.is_array() && s.empty()) return true;
    }
  } catch (const nlohmann::json::exception&) {
  }
  return false;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fuzz::ScratchFile file("sketch", ".sketch");
  if (has_empty_json_stroke(data, size)) return 0;
  const std::string& path = file.write(data, size);
  std::vector<control::Stroke> strokes;
  if (!fuzz::expect_success_or_io_error([&] { strokes = control::read_sketch(path); })) return 0;
  long long points = 0;
  for (const control::Stroke& s : strokes) points += s.rows();
  if (points < 1 || points > 1000000) fuzz::fail("read_sketch returned " + std::to_string(points) + " points");
  const control::SketchOptions options;
  // load_sketch's own test for arc-length timing on a file without the .svg extension.
  const bool svg = std::string_view(reinterpret_cast<const char*>(data), size).find('<') < 8;
  control::Sequence s;
  if (!fuzz::expect_success_or_io_error([&] { s = control::sketch_to_sequence(strokes, options, svg, path); })) return 0;
  if (s.values.rows() < 1 || s.values.cols() != 2) fuzz::fail("sketch_to_sequence returned a bad shape");
  if (s.values.rows() > control::kMaxControlFrames) fuzz::fail("sketch_to_sequence exceeded kMaxControlFrames");
  if (!s.values.allFinite()) fuzz::fail("sketch_to_sequence returned a value that is not finite");
  return 0;
}
