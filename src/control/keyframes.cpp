#include "mamm/control/keyframes.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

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
    return static_cast<int>(std::lround(seconds * t_.fps)) - t_.trimmed;
  }

  int control(const json& o, const std::string& field) const {
    if (o.contains("control_frame")) return whole(o, "control_frame", field);
    if (o.contains("control_time")) return static_cast<int>(std::lround(number(o, "control_time", field) * t_.fps));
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
    const size_t byte = std::min<size_t>(e.byte, text.size());
    const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(byte ? byte - 1 : 0), '\n'));
    throw io::IoError(path, line, "invalid JSON (expected {\"soft\": [...], \"hard\": [...], \"negative\": [...]})");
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
      c.hard.push_back({r.control(a[i], field), r.original(a[i], "frame", "time", field)});
    }
  }
  if (root.contains("negative")) {
    const json& a = r.array(root, "negative");
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string field = "negative[" + std::to_string(i) + "]";
      if (!a[i].is_object()) r.fail(field, "expected an object");
      align::NegativeKeyframe n;
      n.first = r.original(a[i], "first", "from_time", field);
      n.last = r.original(a[i], "last", "to_time", field);
      c.negative.push_back(n);
    }
  }
  return c;
}

}  // namespace mamm::control
