// mamm inspect, mamm convert.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_motion.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/up_axis.hpp"
#include "option_flags.hpp"

namespace mamm::cli {
namespace {

// Reads a BVH file, printing the reader's warnings on stderr ("mamm COMMAND: warning: ...").
motion::Motion read_bvh_warning(const std::string& command, const std::string& path) {
  std::vector<std::string> warnings;
  motion::Motion m = io::read_bvh(path, {}, &warnings);
  for (const std::string& w : warnings)
    std::fprintf(stderr, "mamm %s: warning: %s\n", command.c_str(), w.c_str());
  return m;
}

const std::string kInspectUsage = "usage: mamm inspect FILE.bvh [--json]\n";
const std::vector<FlagSpec> kInspectFlags = {{"--json", "", "print the description as JSON"}};

}  // namespace

int run_inspect(const std::vector<std::string>& words) {
  return guarded("inspect", kInspectUsage, [&] {
    const Args args(words, kInspectFlags);
    if (args.help()) {
      std::printf(
          "%s\nDescribes a BVH file: joints, channels, frames, fps, duration, root height\n"
          "range and a guess of the up axis.\n\noptions:\n%s",
          kInspectUsage.c_str(), format_flags(kInspectFlags).c_str());
      return kExitOk;
    }
    if (args.positional().size() != 1) throw UsageError("expected one BVH file");
    const std::string& path = args.positional()[0];
    const motion::Motion m = read_bvh_warning("inspect", path);
    const Eigen::MatrixXd fk = motion::forward_kinematics(m);
    const motion::UpAxis up = motion::guess_up_axis(m.skeleton, fk);
    const double root_lo = fk.col(up.axis).minCoeff();
    const double root_hi = fk.col(up.axis).maxCoeff();
    std::map<std::string, int> orders;
    int with_position = 0;
    for (const motion::Joint& j : m.skeleton.joints) {
      std::string o;
      for (motion::Channel c : j.channels)
        o += std::string(motion::channel_name(c)).substr(0, 1) +
             (motion::is_rotation(c) ? "r" : "p");
      orders[o.empty() ? "(none)" : o]++;
      if (j.has_position()) ++with_position;
    }
    const char axis_name[3] = {'X', 'Y', 'Z'};
    const std::string up_text = std::string(up.positive ? "+" : "-") + axis_name[up.axis];
    // The legs the foot lock and the foot-skate figure use (motion::find_feet).
    const motion::Feet feet = motion::find_feet(m.skeleton, up);
    auto name_of = [&](int j) {
      return j >= 0 ? m.skeleton.joints[static_cast<size_t>(j)].name : std::string("-");
    };
    nlohmann::json legs = nlohmann::json::array();
    std::string legs_text;
    for (const motion::Leg& l : feet.legs) {
      legs.push_back({{"side", l.side},
                      {"hip", name_of(l.hip)},
                      {"knee", name_of(l.knee)},
                      {"ankle", name_of(l.ankle)},
                      {"toe", name_of(l.toe)}});
      legs_text += "\n            " + l.side + ": " + name_of(l.hip) + " > " + name_of(l.knee) +
                   " > " + name_of(l.ankle) + " > " + name_of(l.toe);
    }
    if (args.has("--json")) {
      nlohmann::json j;
      j["file"] = path;
      j["joints"] = m.joints();
      j["channels"] = m.skeleton.channel_count();
      j["joints_with_position_channels"] = with_position;
      j["frames"] = m.frames();
      j["fps"] = m.fps;
      j["duration_s"] = m.duration();
      j["root_height_range"] = {root_lo, root_hi};
      j["up_axis_guess"] = up_text;
      j["rest_extent"] = m.skeleton.rest_extent();
      j["channel_orders"] = orders;
      j["feet"] = {{"how", feet.how}, {"legs", legs}};
      nlohmann::json names = nlohmann::json::array();
      for (const motion::Joint& jt : m.skeleton.joints) names.push_back(jt.name);
      j["joint_names"] = names;
      std::printf("%s\n", j.dump(2).c_str());
      return kExitOk;
    }
    std::printf("file        %s\n", path.c_str());
    std::printf("joints      %d (%d channels; %d joint%s with position channels)\n", m.joints(),
                m.skeleton.channel_count(), with_position, with_position == 1 ? "" : "s");
    std::printf("frames      %d at %.4g fps (%.3f s)\n", m.frames(), m.fps, m.duration());
    std::printf("root height %.4g to %.4g along %s (file units)\n", root_lo, root_hi,
                up_text.c_str());
    std::printf("up axis     %s (guess)\n", up_text.c_str());
    std::printf("rest extent %.4g (file units)\n", m.skeleton.rest_extent());
    std::printf("feet        %s%s\n", feet.how.c_str(), legs_text.c_str());
    std::printf("channels   ");
    for (const auto& [o, n] : orders) std::printf(" %s x%d", o.c_str(), n);
    std::printf("\n");
    return kExitOk;
  });
}

namespace {
const std::string kConvertUsage =
    "usage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]\n";
std::vector<FlagSpec> convert_flags() {
  std::vector<FlagSpec> f = {
      {"--fps", "F",
       "resample to F frames per second (slerp of rotations); default: keep every frame"},
      {"--gltf-scale", "M",
       "metres per file unit in a .glb / .gltf output (default: picked from the skeleton's size, "
       "docs/gltf.md)"}};
  for (const FlagSpec& s : option_flags({"up"})) f.push_back(s);
  return f;
}
}  // namespace

int run_convert(const std::vector<std::string>& words) {
  const std::vector<FlagSpec> flags = convert_flags();
  return guarded("convert", kConvertUsage, [&] {
    const Args args(words, flags);
    if (args.help()) {
      std::printf(
          "%s\nRe-writes a BVH file in the subset that Blender and three.js read the same way:\n"
          "ROOT OFFSET 0 0 0 with 6 channels, 3 rotation channels elsewhere in each joint's own\n"
          "order; position channels (with OFFSET 0 0 0) only on joints whose translation leaves\n"
          "their OFFSET. Frame lines beyond the 'Frames:' count are ignored with a warning.\n"
          "An OUT ending in .glb or .gltf gets glTF 2.0 instead: a skinned armature and one\n"
          "animation, in metres with +Y up (--up and --gltf-scale say how to convert; see\n"
          "docs/gltf.md). The output is written to a temporary file and renamed into place.\n\n"
          "options:\n%s",
          kConvertUsage.c_str(), format_flags(flags).c_str());
      return kExitOk;
    }
    if (args.positional().size() != 2) throw UsageError("expected an input and an output file");
    const std::optional<double> fps = args.number("--fps", 1e-3, 10000.0);
    if (!io::gltf_container_for(args.positional()[1]) &&
        (args.has("--gltf-scale") || args.has("--up"))) {
      throw UsageError("--gltf-scale and --up apply to a .glb or .gltf output only");
    }
    io::GltfOptions gltf;
    gltf.scale = args.number("--gltf-scale", 1e-9, 1e9).value_or(0.0);
    gltf.up = options_from_flags(args).up;
    motion::Motion m = read_bvh_warning("convert", args.positional()[0]);
    if (fps) m = motion::resample(m, *fps);
    io::write_motion(args.positional()[1], m, gltf);
    std::printf("wrote %s: %d frames at %.4g fps\n", args.positional()[1].c_str(), m.frames(),
                m.fps);
    return kExitOk;
  });
}

}  // namespace mamm::cli
