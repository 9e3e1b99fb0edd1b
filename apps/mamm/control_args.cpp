#include "control_args.hpp"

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
  return lo;
}

}  // namespace mamm::cli
