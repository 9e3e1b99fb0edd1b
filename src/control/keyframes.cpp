#include "mamm/control/keyframes.hpp"

#include "mamm/control/load.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <initializer_list>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"

namespace mamm::control {
namespace {

using nlohmann::json;

class Reader {
 public:
  Reader(const std::string& path, const KeyframeTiming& t) : path_(path), t_(t) {}

  [[noreturn]] void fail(const std::string& field, const std::string& msg) const {
    throw io::IoError(path_, 0, field + ": " + msg);
  }

  double number(const json& o, const std::string& key, const std::string& field) const {
    const json& v = o.at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(field + "." + key, "expected a number");
    return v.get<double>();
  }

  int whole(const json& o, const std::string& key, const std::string& field) const {
    const double v = number(o, key, field);
    if (v != std::floor(v) || std::abs(v) > 1e9) fail(field + "." + key, "expected a whole number");
    return static_cast<int>(v);
  }

  // An original frame at the working rate, from "frame" (file frames) or "time" (seconds).
  int original(const json& o, const std::string& frame_key, const std::string& time_key, const std::string& field) const {
    double seconds = 0.0;
    if (o.contains(frame_key)) {
      seconds = whole(o, frame_key, field) / t_.original_fps;
    } else if (o.contains(time_key)) {
      seconds = number(o, time_key, field);
    } else {
      fail(field, "needs \"" + frame_key + "\" (a frame of the original) or \"" + time_key + "\" (seconds)");
    }
    return to_frame(seconds * t_.fps, field + "." + (o.contains(frame_key) ? frame_key : time_key)) - t_.trimmed;
  }

  // A frame index from a position in frames; refuses values no clip can reach.
  int to_frame(double frames, const std::string& field) const {
    if (!(std::abs(frames) <= 1e8)) fail(field, "out of range (more than 10^8 frames)");
    return static_cast<int>(std::lround(frames));
  }

  // Refuses fields this entry kind does not know (a typo would otherwise be ignored).
  void known_fields(const json& o, std::initializer_list<const char*> names, const std::string& field) const {
    for (const auto& item : o.items()) {
      const std::string key = item.key();  // a plain variable: lambdas may capture it (clang 14)
      if (std::none_of(names.begin(), names.end(), [&](const char* n) { return key == n; })) {
        std::string list;
        for (const char* n : names) list += std::string(list.empty() ? "" : ", ") + "\"" + n + "\"";
        fail(field + "." + key, "unknown field (expected " + list + ")");
      }
    }
  }

  int control(const json& o, const std::string& field) const {
    if (o.contains("control_frame")) return whole(o, "control_frame", field);
    if (o.contains("control_time")) return to_frame(number(o, "control_time", field) * t_.fps, field + ".control_time");
    fail(field, "needs \"control_frame\" or \"control_time\"");
  }

  const json& array(const json& root, const std::string& key) const {
    const json& a = root.at(key);
    if (!a.is_array()) fail(key, "expected an array");
    return a;
  }

 private:
  const std::string& path_;
  KeyframeTiming t_;
};

}  // namespace

align::Constraints load_keyframes(const std::string& path, const KeyframeTiming& timing) {
  const std::string text = io::read_file(path);
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    throw io::IoError(path, json_error_line(text, e.byte),
                      "invalid JSON (expected {\"soft\": [...], \"hard\": [...], \"negative\": [...]})");
  } catch (const json::exception& e) {  // e.g. a number too large for a double
    throw io::IoError(path, 0, std::string("invalid JSON: ") + e.what());
  }
  const Reader r(path, timing);
  if (!root.is_object()) r.fail("(top level)", "expected an object with \"soft\", \"hard\" and \"negative\" arrays");
  for (const auto& [key, value] : root.items()) {
    if (key != "soft" && key != "hard" && key != "negative") {
      r.fail(key, "unknown field (expected \"soft\", \"hard\" or \"negative\")");
    }
  }
  align::Constraints c;
  if (root.contains("soft")) {
    const json& a = r.array(root, "soft");
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string field = "soft[" + std::to_string(i) + "]";
      if (!a[i].is_object()) r.fail(field, "expected an object");
      r.known_fields(a[i], {"control_frame", "control_time", "control", "frame", "time", "weight"}, field);
      if (a[i].contains("control") + a[i].contains("control_frame") + a[i].contains("control_time") > 1) {
        r.fail(field, "give one of \"control_frame\", \"control_time\" or \"control\"");
      }
      align::SoftKeyframe k;
      if (a[i].contains("control")) {
        const json& v = a[i]["control"];
        if (!v.is_array() || v.empty()) r.fail(field + ".control", "expected an array of numbers");
        k.control_value.resize(static_cast<Eigen::Index>(v.size()));
        for (size_t d = 0; d < v.size(); ++d) {
          if (!v[d].is_number()) r.fail(field + ".control", "expected an array of numbers");
          k.control_value[static_cast<Eigen::Index>(d)] = v[d].get<double>();
        }
      } else {
        k.control_frame = r.control(a[i], field);
      }
      k.frame = r.original(a[i], "frame", "time", field);
      if (a[i].contains("weight")) k.weight = r.number(a[i], "weight", field);
      if (!(k.weight > 0.0)) r.fail(field + ".weight", "must be > 0");
      c.soft.push_back(k);
    }
  }
  if (root.contains("hard")) {
    const json& a = r.array(root, "hard");
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string field = "hard[" + std::to_string(i) + "]";
      if (!a[i].is_object()) r.fail(field, "expected an object");
      r.known_fields(a[i], {"control_frame", "control_time", "frame", "time"}, field);
      c.hard.push_back({r.control(a[i], field), r.original(a[i], "frame", "time", field)});
    }
  }
  if (root.contains("negative")) {
    const json& a = r.array(root, "negative");
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string field = "negative[" + std::to_string(i) + "]";
      if (!a[i].is_object()) r.fail(field, "expected an object");
      r.known_fields(a[i], {"first", "last", "from_time", "to_time"}, field);
      align::NegativeKeyframe n;
      n.first = r.original(a[i], "first", "from_time", field);
      n.last = r.original(a[i], "last", "to_time", field);
      c.negative.push_back(n);
    }
  }
  return c;
}

}  // namespace mamm::control
