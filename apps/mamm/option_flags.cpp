#include "control_args.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mamm::cli {

control::Kind control_kind(const Args& args, const std::string& path) {
  if (auto t = args.get("--control-type")) {
    try {
      return control::parse_kind(*t);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
  }
  return control::infer_kind(path);
}

control::LoadOptions control_load_options(const Args& args, double fps) {
  control::LoadOptions lo;
  lo.fps = args.number("--control-fps", 0.001, 10000.0).value_or(fps);
  lo.sketch_fps = fps;
  lo.audio_fps = fps;
  lo.audio_standardize = args.has("--standardize");
  if (auto v = args.number("--sigma", 0.0, 1000.0)) lo.sketch_sigma = *v;
  if (auto range = args.get("--control-range")) {
    double s0 = 0, s1 = 0;
    char colon = 0;
    std::istringstream in(*range);
    if (!(in >> s0 >> colon >> s1) || colon != ':' || !in.eof() || !(s0 >= 0) || !(s1 > s0) || !std::isfinite(s1)) {
      throw UsageError("option '--control-range' expects S0:S1 in seconds with 0 <= S0 < S1, got '" + *range + "'");
    }
    lo.start = s0;
    lo.end = s1;
  }
  return lo;
}

}  // namespace mamm::cli
