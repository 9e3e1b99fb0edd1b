#include "mamm/control/keyframes.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "mamm/control/load.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"

namespace mamm::control {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& field, const std::string& msg) {
  throw KeyframeError(field + ": " + msg);
}

double number(const json& v, const std::string& field) {
  if (!v.is_number() || !std::isfinite(v.get<double>())) fail(field, "expected a number");
  return v.get<double>();
}

double whole(const json& v, const std::string& field) {
  const double d = number(v, field);
  if (d != std::floor(d) || std::abs(d) > 1e9) fail(field, "expected a whole number");
  return d;
}

// A frame index from a position in frames; refuses values no clip can reach.
int to_frame(double frames, const std::string& field) {
  if (!(std::abs(frames) <= 1e8)) fail(field, "out of range (more than 10^8 frames)");
  return static_cast<int>(std::lround(frames));
}

// How one field name is read: its unit.
enum class Unit { FileFrame, WorkingFrame, FileSeconds, OutputFrame, OutputSeconds, GivenSeconds };

struct Name {
  const char* key;
  Unit unit;
};

class Reader {
 public:
  Reader(const KeyframeTiming& t, KeyframeNames names)
      : t_(t), studio_(names == KeyframeNames::Studio) {}

  // Refuses fields this entry kind does not know (a typo would otherwise be ignored).
  static void known_fields(const json& o, const std::vector<const char*>& names,
                           const std::string& field) {
    for (const auto& item : o.items()) {
      const std::string key = item.key();  // a plain variable: lambdas may capture it (clang 14)
      if (std::none_of(names.begin(), names.end(), [&](const char* n) { return key == n; })) {
        std::string list;
        for (const char* n : names) list += std::string(list.empty() ? "" : ", ") + "\"" + n + "\"";
        fail(field + "." + key, "unknown field (expected " + list + ")");
      }
    }
  }

  // The one of `names` that `o` has; fails when it has none (`what` describes them) or several.
  static Name pick(const json& o, const std::vector<Name>& names, const std::string& field,
                   const std::string& what) {
    const Name* found = nullptr;
    for (const Name& n : names) {
      if (!o.contains(n.key)) continue;
      if (found != nullptr)
        fail(field, std::string("give only one of \"") + found->key + "\" and \"" + n.key + "\"");
      found = &n;
    }
    if (found == nullptr) fail(field, "needs " + what);
    return *found;
  }

  // The clip an entry names ("clip"), or null when it names none and may (a single original).
  const KeyframeClip* clip(const json& o, const std::string& field) const {
    if (!o.contains("clip")) {
      if (t_.clips.size() > 1) {
        std::string list;
        for (size_t c = 0; c < t_.clips.size() && c < 4; ++c)
          list += (c > 0 ? ", " : "") + t_.clips[c].name;
        if (t_.clips.size() > 4) list += ", ...";
        fail(field, "needs \"clip\": the original is a library of " +
                        std::to_string(t_.clips.size()) + " clips (" + list +
                        "); name one by file name or 0-based index");
      }
      return nullptr;
    }
    const json& v = o["clip"];
    const std::string f = field + ".clip";
    if (t_.clips.empty()) fail(f, "the original has no clips to name");
    if (v.is_number()) {
      const double i = whole(v, f);
      if (i < 0 || i >= static_cast<double>(t_.clips.size())) {
        fail(f, "clip index " + std::to_string(static_cast<long long>(i)) + " is outside 0.." +
                    std::to_string(t_.clips.size() - 1));
      }
      return &t_.clips[static_cast<size_t>(i)];
    }
    if (!v.is_string()) fail(f, "expected a clip's file name or 0-based index");
    const std::string want = v.get<std::string>();
    auto tail = [](const std::string& p) {
      const size_t slash = p.find_last_of('/');
      return slash == std::string::npos ? p : p.substr(slash + 1);
    };
    const KeyframeClip* found = nullptr;
    for (const KeyframeClip& c : t_.clips) {
      if (c.name == want) return &c;
    }
    for (const KeyframeClip& c : t_.clips) {
      if (tail(c.name) == tail(want)) {
        if (found != nullptr) fail(f, "\"" + want + "\" names more than one clip; give its index");
        found = &c;
      }
    }
    if (found == nullptr) fail(f, "no clip \"" + want + "\" in the library");
    return found;
  }

  // A frame of clip `c` (null: the single original) from a value in `unit`; in a clip, checked
  // to lie in it and counted from the library's first frame.
  int frame(const json& v, Unit unit, const std::string& field, const KeyframeClip* c) const {
    if (c == nullptr) return frame(v, unit, field);
    KeyframeTiming t = t_;
    t.original_fps = c->original_fps;
    t.trimmed = c->trimmed;
    const int f =
        Reader(t, studio_ ? KeyframeNames::Studio : KeyframeNames::File).frame(v, unit, field);
    if (f < 0 || f >= c->frames) {
      fail(field, "frame " + std::to_string(f) + " at the working rate is outside clip \"" +
                      c->name + "\"'s frames 0.." + std::to_string(c->frames - 1));
    }
    return c->first + f;
  }

  // A frame from a value in `unit`.
  int frame(const json& v, Unit unit, const std::string& field) const {
    switch (unit) {
      case Unit::FileFrame:
        return to_frame(whole(v, field) / t_.original_fps * t_.fps, field) - t_.trimmed;
      case Unit::WorkingFrame:
      case Unit::OutputFrame:
        return to_frame(whole(v, field), field);
      case Unit::FileSeconds:
        return to_frame(number(v, field) * t_.fps, field) - t_.trimmed;
      case Unit::OutputSeconds:
        return to_frame(number(v, field) * t_.fps, field);
      case Unit::GivenSeconds: {
        const double f = number(v, field) * t_.fps;
        const int given = t_.control_frames_given, out = t_.output_frames;
        const double scaled = given > 1 && out > 0 ? f * (out - 1) / (given - 1) : f;
        return to_frame(scaled, field);
      }
    }
    return 0;
  }

  std::vector<Name> original_names() const {
    if (studio_)
      return {{"original_frame", Unit::FileFrame},
              {"original_time", Unit::FileSeconds},
              {"frame", Unit::WorkingFrame}};
    return {{"original_frame", Unit::FileFrame},
            {"original_time", Unit::FileSeconds},
            {"frame", Unit::FileFrame},
            {"time", Unit::FileSeconds}};
  }
  std::vector<Name> output_names() const {
    if (studio_)
      return {{"output_frame", Unit::OutputFrame},
              {"output_time", Unit::OutputSeconds},
              {"control_frame", Unit::OutputFrame},
              {"time", Unit::GivenSeconds}};
    return {{"output_frame", Unit::OutputFrame},
            {"output_time", Unit::OutputSeconds},
            {"control_frame", Unit::OutputFrame},
            {"control_time", Unit::OutputSeconds}};
  }
  std::vector<const char*> value_names() const {
    if (studio_) return {"control", "point", "value"};
    return {"control"};
  }

  int original(const json& o, const std::string& field) const {
    const Name n =
        pick(o, original_names(), field,
             "\"original_frame\" (a frame of the original file) or \"original_time\" (seconds)");
    return frame(o[n.key], n.unit, field + "." + n.key, clip(o, field));
  }

  int output(const json& o, const std::string& field) const {
    const Name n = pick(o, output_names(), field,
                        "\"output_frame\" (a frame of the output) or \"output_time\" (seconds)");
    return frame(o[n.key], n.unit, field + "." + n.key);
  }

  align::SoftKeyframe soft(const json& o, const std::string& field) const {
    if (!o.is_object()) fail(field, "expected an object");
    std::vector<const char*> known;
    for (const Name& n : output_names()) known.push_back(n.key);
    for (const char* n : value_names()) known.push_back(n);
    for (const Name& n : original_names()) known.push_back(n.key);
    known.push_back("weight");
    known.push_back("clip");
    known_fields(o, known, field);
    align::SoftKeyframe k;
    const char* value_key = nullptr;
    for (const char* n : value_names()) {
      if (o.contains(n)) {
        if (value_key != nullptr)
          fail(field, std::string("give only one of \"") + value_key + "\" and \"" + n + "\"");
        value_key = n;
      }
    }
    if (value_key != nullptr) {
      for (const Name& n : output_names()) {
        if (o.contains(n.key))
          fail(field, std::string("give only one of \"") + value_key + "\" and \"" + n.key + "\"");
      }
      const json& v = o[value_key];
      const std::string f = field + "." + value_key;
      if (!v.is_array() || v.empty()) fail(f, "expected an array of numbers");
      Eigen::VectorXd raw(static_cast<Eigen::Index>(v.size()));
      for (size_t d = 0; d < v.size(); ++d) {
        if (!v[d].is_number() || !std::isfinite(v[d].get<double>()))
          fail(f, "expected an array of numbers");
        raw[static_cast<Eigen::Index>(d)] = v[d].get<double>();
      }
      k.control_value = t_.control_value(raw);
    } else {
      k.control_frame = output(o, field);
    }
    k.frame = original(o, field);
    if (o.contains("weight")) k.weight = number(o["weight"], field + ".weight");
    if (!(k.weight > 0.0)) fail(field + ".weight", "must be > 0");
    return k;
  }

  align::HardKeyframe hard(const json& o, const std::string& field) const {
    if (!o.is_object()) fail(field, "expected an object");
    std::vector<const char*> known;
    for (const Name& n : output_names()) known.push_back(n.key);
    for (const Name& n : original_names()) known.push_back(n.key);
    known.push_back("clip");
    known_fields(o, known, field);
    const int out = output(o, field);
    return {out, original(o, field)};
  }

  align::NegativeKeyframe negative(const json& o, const std::string& field) const {
    if (!o.is_object()) fail(field, "expected an object");
    std::vector<const char*> known = {"original_frames", "original_times", "first", "last", "clip"};
    if (!studio_) {
      known.push_back("from_time");
      known.push_back("to_time");
    }
    known_fields(o, known, field);
    const KeyframeClip* c = clip(o, field);
    const bool pair_given = o.contains("original_frames") || o.contains("original_times");
    if (pair_given) {
      const char* key = o.contains("original_frames") ? "original_frames" : "original_times";
      if (o.size() != (o.contains("clip") ? 2u : 1u)) {
        fail(field, std::string("give \"") + key + "\" " +
                        (o.contains("clip") ? "with \"clip\" alone" : "alone"));
      }
      const json& v = o[key];
      const std::string f = field + "." + key;
      if (!v.is_array() || v.size() != 2) fail(f, "expected [first, last]");
      const Unit unit = std::string(key) == "original_frames" ? Unit::FileFrame : Unit::FileSeconds;
      return {frame(v[0], unit, f + "[0]", c), frame(v[1], unit, f + "[1]", c)};
    }
    const Unit frames = studio_ ? Unit::WorkingFrame : Unit::FileFrame;
    auto end = [&](const char* frame_key, const char* time_key) {
      if (o.contains(frame_key)) return frame(o[frame_key], frames, field + "." + frame_key, c);
      if (!studio_ && o.contains(time_key))
        return frame(o[time_key], Unit::FileSeconds, field + "." + time_key, c);
      fail(field,
           "needs \"original_frames\": [first, last] (frames of the original file) or "
           "\"original_times\": [from, to] (seconds)");
    };
    const int first = end("first", "from_time");
    return {first, end("last", "to_time")};
  }

 private:
  const KeyframeTiming& t_;
  bool studio_;
};

}  // namespace

int KeyframeTiming::original_frame(double file_frame) const {
  return static_cast<int>(std::lround(file_frame / original_fps * fps)) - trimmed;
}

int KeyframeTiming::original_frame_of_time(double seconds) const {
  return static_cast<int>(std::lround(seconds * fps)) - trimmed;
}

int KeyframeTiming::output_frame_of_time(double seconds) const {
  return static_cast<int>(std::lround(seconds * fps));
}

Eigen::VectorXd KeyframeTiming::control_value(const Eigen::VectorXd& raw) const {
  if (control_offset.size() != raw.size()) return raw;
  return ((raw.transpose() - control_offset) * control_scale).transpose();
}

align::Constraints keyframes_from_json(const json& root, const KeyframeTiming& timing,
                                       KeyframeNames names) {
  const Reader r(timing, names);
  if (!root.is_object())
    fail("(top level)", "expected an object with \"soft\", \"hard\" and \"negative\" arrays");
  for (const auto& [key, value] : root.items()) {
    if (key != "soft" && key != "hard" && key != "negative")
      fail(key, "unknown field (expected \"soft\", \"hard\" or \"negative\")");
  }
  auto array = [&](const char* key) -> const json& {
    const json& a = root.at(key);
    if (!a.is_array()) fail(key, "expected an array");
    return a;
  };
  align::Constraints c;
  if (root.contains("soft")) {
    const json& a = array("soft");
    for (size_t i = 0; i < a.size(); ++i)
      c.soft.push_back(r.soft(a[i], "soft[" + std::to_string(i) + "]"));
  }
  if (root.contains("hard")) {
    const json& a = array("hard");
    for (size_t i = 0; i < a.size(); ++i)
      c.hard.push_back(r.hard(a[i], "hard[" + std::to_string(i) + "]"));
  }
  if (root.contains("negative")) {
    const json& a = array("negative");
    for (size_t i = 0; i < a.size(); ++i)
      c.negative.push_back(r.negative(a[i], "negative[" + std::to_string(i) + "]"));
  }
  return c;
}

align::Constraints load_keyframes(const std::string& path, const KeyframeTiming& timing) {
  const std::string text = io::read_file(path);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw io::IoError(
        path, json_error_line(text, e.byte),
        "invalid JSON (expected {\"soft\": [...], \"hard\": [...], \"negative\": [...]})");
  } catch (const json::exception& e) {  // e.g. a number too large for a double
    throw io::IoError(path, 0, std::string("invalid JSON: ") + e.what());
  }
  try {
    return keyframes_from_json(root, timing, KeyframeNames::File);
  } catch (const KeyframeError& e) {
    throw io::IoError(path, 0, e.what());
  }
}

}  // namespace mamm::control
