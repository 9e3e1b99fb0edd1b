#include "mamm/pipeline/prepared_original.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>

#include "mamm/io/error.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/pose_speed.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"
#include "mamm/pipeline/format_number.hpp"

namespace mamm::pipeline {
namespace {

// Numbers in messages.
const auto num = format_number;

// Frames [first, first + count) of a motion.
motion::Motion cut(const motion::Motion& m, int first, int count) {
  motion::Motion out = motion::drop_leading(m, first);
  out.translations.conservativeResize(count, Eigen::NoChange);
  out.rotations.resize(static_cast<size_t>(count) * static_cast<size_t>(m.joints()));
  return out;
}

}  // namespace

int min_frames(int patch) { return patch + 1; }

control::KeyframeTiming PreparedOriginal::keyframe_timing(double fps) const {
  control::KeyframeTiming t;
  t.fps = fps;
  t.original_fps = source_fps;
  t.trimmed = trimmed;
  for (const OriginalClip& c : clips)
    t.clips.push_back({c.name, c.first, c.frames, c.source_fps, c.trimmed});
  return t;
}

PreparedOriginal prepare_original(const motion::Motion& source, const RunOptions& options,
                                  const std::string& name) {
  if (const std::string m = options.validate(); !m.empty()) throw std::invalid_argument(m);
  if (const std::string v = source.skeleton.validate(); !v.empty()) throw io::IoError(name, 0, v);
  const int patch = options.align.patch;
  const int need = min_frames(patch);
  const std::string need_text =
      "need at least " + std::to_string(need) + " (two patches of " + std::to_string(patch) + ")";
  PreparedOriginal o;
  o.name = name;
  o.source_frames = source.frames();
  o.source_fps = source.fps;
  if (source.frames() < 1) throw io::IoError(name, 0, "has no frames; " + need_text);
  motion::Motion m = motion::resample(source, options.fps);
  const int trimmed = options.trim < 0 ? motion::leading_outliers(m) : options.trim;
  if (m.frames() - trimmed < need) {
    throw io::IoError(name, 0,
                      "too short: " + std::to_string(m.frames()) + " frames at " +
                          num(options.fps) + " fps after trimming " + std::to_string(trimmed) +
                          ", " + need_text);
  }
  m = motion::drop_leading(m, trimmed);
  o.trimmed = o.trimmed_outliers = trimmed;
  if (options.range) {
    // Seconds of the original on its own clock (before trimming).
    const int f0 =
        std::max(0, static_cast<int>(std::lround(options.range->start * options.fps)) - trimmed);
    const int f1 = std::min(
        static_cast<int>(std::lround(options.range->end * options.fps)) - trimmed, m.frames() - 1);
    if (f1 - f0 + 1 < need) {
      throw io::IoError(name, 0,
                        "the range " + to_string(*options.range) + " s leaves " +
                            std::to_string(std::max(f1 - f0 + 1, 0)) + " frames at " +
                            num(options.fps) + " fps after trimming " + std::to_string(trimmed) +
                            ", " + need_text);
    }
    m = cut(m, f0, f1 - f0 + 1);
    o.trimmed += f0;
  }
  o.motion = std::move(m);
  o.layout = motion::feature_layout(o.motion, options.up);
  o.X = motion::encode(o.motion, o.layout);
  if (!o.X.allFinite())
    throw io::IoError(name, 0, "the motion's values give NaN or infinite features");
  o.feet = motion::find_feet(o.motion.skeleton, o.layout.up);
  const Eigen::MatrixXd fk = motion::forward_kinematics(o.motion);
  o.largest_step = motion::largest_mean_step(fk);
  if (o.feet.found()) {
    o.floor = motion::floor_height(fk, o.feet, o.layout.up);
    o.contacts = motion::detect_contacts(o.motion, fk, o.feet, o.layout.up, o.floor);
    o.swing = motion::swing_clearance(o.motion, fk, o.feet, o.layout.up, o.floor);
  }
  o.clips.push_back(
      {name, 0, o.frames(), o.source_frames, o.source_fps, o.trimmed, o.trimmed_outliers});
  return o;
}

std::vector<int> PreparedOriginal::clip_frames() const {
  std::vector<int> n;
  if (!library()) return n;
  for (const OriginalClip& c : clips) n.push_back(c.frames);
  return n;
}

int PreparedOriginal::clip_of(int f) const {
  int c = 0;
  while (c + 1 < static_cast<int>(clips.size()) && clips[static_cast<size_t>(c) + 1].first <= f)
    ++c;
  return c;
}

std::vector<std::string> expand_motion_paths(const std::vector<std::string>& paths) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    if (!fs::is_directory(p, ec)) {  // a file, or a path the BVH reader will report
      out.push_back(p);
      continue;
    }
    std::vector<std::string> found;
    for (const fs::directory_entry& e : fs::directory_iterator(p, ec)) {
      std::string ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(),
                     [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
      std::error_code ec2;
      if (ext == ".bvh" && e.is_regular_file(ec2)) found.push_back(e.path().string());
    }
    if (ec) throw io::IoError(p, 0, "cannot list the folder: " + ec.message());
    if (found.empty()) throw io::IoError(p, 0, "the folder holds no .bvh file");
    std::sort(found.begin(), found.end());
    out.insert(out.end(), found.begin(), found.end());
  }
  return out;
}

std::string skeleton_difference(const motion::Skeleton& a, const std::string& a_name,
                                const motion::Skeleton& b) {
  auto channels = [](const motion::Joint& j) {
    std::string t;
    for (const motion::Channel c : j.channels)
      t += std::string(t.empty() ? "" : " ") + motion::channel_name(c);
    return t.empty() ? std::string("(none)") : t;
  };
  const int n = std::min(a.size(), b.size());
  for (int i = 0; i < n; ++i) {
    const motion::Joint& ja = a.joints[static_cast<size_t>(i)];
    const motion::Joint& jb = b.joints[static_cast<size_t>(i)];
    const std::string at = "joint " + std::to_string(i) + " ";
    if (ja.name != jb.name) return at + "is '" + jb.name + "' here, '" + ja.name + "' in " + a_name;
    if (ja.parent != jb.parent) {
      auto parent = [](const motion::Skeleton& s, int p) {
        return p < 0 ? std::string("none (a root)")
                     : "'" + s.joints[static_cast<size_t>(p)].name + "'";
      };
      return at + "'" + jb.name + "' has parent " + parent(b, jb.parent) + " here, " +
             parent(a, ja.parent) + " in " + a_name;
    }
    if (ja.channels != jb.channels) {
      return at + "'" + jb.name + "' has channels " + channels(jb) + " here, " + channels(ja) +
             " in " + a_name;
    }
  }
  if (a.size() != b.size()) {
    const bool more = b.size() > a.size();
    const motion::Skeleton& longer = more ? b : a;
    return "has " + std::to_string(b.size()) + " joints, " + a_name + " has " +
           std::to_string(a.size()) + " (joint " + std::to_string(n) + " '" +
           longer.joints[static_cast<size_t>(n)].name + "' is only in " +
           (more ? std::string("this file") : a_name) + ")";
  }
  return {};
}

PreparedOriginal prepare_library(const std::vector<motion::Motion>& sources,
                                 const std::vector<std::string>& names, const RunOptions& options) {
  if (sources.empty()) throw std::invalid_argument("a library needs at least one motion");
  if (names.size() != sources.size())
    throw std::invalid_argument("a library needs one name per motion");
  if (sources.size() == 1) return prepare_original(sources[0], options, names[0]);
  // The builder's checks and order: a range, then the skeletons, then the clips' preparation.
  LibraryBuilder builder(options, sources.size());
  for (size_t i = 0; i < sources.size(); ++i) builder.add(sources[i], names[i]);
  return builder.finish();
}

LibraryBuilder::LibraryBuilder(const RunOptions& options, size_t clips)
    : options_(options), expected_(clips) {
  if (clips == 0) throw std::invalid_argument("a library needs at least one motion");
  clips_.reserve(clips);
}

void LibraryBuilder::add(const motion::Motion& source, const std::string& name) {
  if (added_ >= expected_)
    throw std::logic_error("LibraryBuilder: more clips added than announced");
  if (added_ == 0) {
    first_skeleton_ = source.skeleton;
    first_name_ = name;
  } else {
    if (options_.range) {
      throw io::IoError(name, 0,
                        "a range (" + to_string(*options_.range) +
                            " s) applies to a single original, not to a library of " +
                            std::to_string(expected_) + " clips");
    }
    if (const std::string d = skeleton_difference(first_skeleton_, first_name_, source.skeleton);
        !d.empty()) {
      throw io::IoError(name, 0, "not the same skeleton as " + first_name_ + ": " + d);
    }
  }
  ++added_;
  if (failed_) return;  // only the skeletons are checked after a clip that failed
  try {
    if (clips_.empty()) {
      clips_.push_back(prepare_original(source, options_, name));
      return;
    }
    const PreparedOriginal& first = clips_.front();
    RunOptions same_up = options_;
    same_up.up = first.layout.up;
    PreparedOriginal c = prepare_original(source, same_up, name);
    // The first clip's layout with this clip's own start: the same channels and forward axis.
    motion::FeatureLayout layout = first.layout;
    layout.start_position = c.motion.translation(0, 0);
    layout.start_heading =
        motion::heading_of(c.motion.rotation(0, 0), layout.up, layout.forward_axis);
    c.X = motion::encode(c.motion, layout);
    if (!c.X.allFinite())
      throw io::IoError(name, 0, "the motion's values give NaN or infinite features");
    clips_.push_back(std::move(c));
  } catch (...) {
    failed_ = std::current_exception();
    clips_.clear();
  }
}

PreparedOriginal LibraryBuilder::finish() {
  if (added_ != expected_)
    throw std::logic_error("LibraryBuilder: " + std::to_string(added_) + " of " +
                           std::to_string(expected_) + " clips added");
  if (failed_) std::rethrow_exception(failed_);
  std::vector<PreparedOriginal> clips = std::move(clips_);
  clips_.clear();
  if (clips.size() == 1) return std::move(clips.front());
  PreparedOriginal& lib = clips.front();
  int total = 0;
  for (const PreparedOriginal& c : clips) total += c.frames();
  // Concatenate: X, the motion's frames and the contacts, clip after clip.
  const int joints = lib.motion.joints();
  Eigen::MatrixXd X(total, lib.X.cols());
  Eigen::MatrixXd translations(total, lib.motion.translations.cols());
  Eigen::MatrixXd contacts(lib.feet.found() ? total : 0, lib.contacts.cols());
  std::vector<Eigen::Quaterniond> rotations;
  rotations.reserve(static_cast<size_t>(total) * static_cast<size_t>(joints));
  double floor_sum = 0.0;
  int at = 0;
  for (size_t i = 0; i < clips.size(); ++i) {
    PreparedOriginal& c = clips[i];
    const int n = c.frames();
    X.middleRows(at, n) = c.X;
    translations.middleRows(at, n) = c.motion.translations;
    rotations.insert(rotations.end(), c.motion.rotations.begin(), c.motion.rotations.end());
    if (contacts.rows() > 0) contacts.middleRows(at, n) = c.contacts;
    floor_sum += c.floor * n;
    lib.largest_step = std::max(lib.largest_step, c.largest_step);  // no step between clips
    if (i > 0) {
      lib.clips.push_back(
          {c.name, at, n, c.source_frames, c.source_fps, c.trimmed, c.trimmed_outliers});
      // Its copy is in the library now: drop it (the swing clearance below keeps its own).
      c.X = Eigen::MatrixXd();
      c.motion.translations = Eigen::MatrixXd();
      c.motion.rotations = {};
      c.contacts = Eigen::MatrixXd();
    }
    at += n;
  }
  lib.X = std::move(X);
  lib.motion.translations = std::move(translations);
  lib.motion.rotations = std::move(rotations);
  lib.contacts = std::move(contacts);
  // The floor the output and the foot lock use: the clips' floors weighted by their frames.
  if (lib.feet.found()) lib.floor = floor_sum / total;
  // The swing clearance: per speed bin (the same edges for every clip of one skeleton) the lowest
  // of the clips' clearances, as high above the joint floor: a library's foot may pass as low as
  // any of its clips lets one pass.
  if (lib.feet.found()) {
    std::map<double, double> lowest;
    for (const PreparedOriginal& c : clips) {
      for (size_t i = 0; i < c.swing.min_speed.size(); ++i) {
        const auto [it, added] = lowest.emplace(c.swing.min_speed[i], c.swing.height[i]);
        if (!added) it->second = std::min(it->second, c.swing.height[i]);
      }
    }
    // The ground: the lowest any clip's feet reach (taken before lib, the first clip, is reset:
    // reset first, its ground read as -infinity and the library's ground pass was off).
    // Its stance top: the highest any clip's lowest foot reaches (the range of the whole
    // library's, as physical_quality measures a library output against).
    double ground = std::numeric_limits<double>::infinity();
    double top = -std::numeric_limits<double>::infinity();
    for (const PreparedOriginal& c : clips) {
      ground = std::min(ground, c.swing.ground);
      top = std::max(top, c.swing.stance_top);
    }
    lib.swing = {};
    lib.swing.floor = lib.floor;
    if (std::isfinite(ground)) lib.swing.ground = ground;
    if (std::isfinite(top)) lib.swing.stance_top = top;
    for (const auto& [speed, height] : lowest) {
      lib.swing.min_speed.push_back(speed);
      lib.swing.height.push_back(height);
    }
  }
  return std::move(lib);
}

}  // namespace mamm::pipeline
