#include "request.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "mamm/control/keyframes.hpp"
#include "mamm/control/sketch.hpp"
#include "mamm/io/error.hpp"
#include "mamm/pipeline/format_number.hpp"
#include "mamm/pipeline/preview.hpp"
#include "studio_core.hpp"

namespace mamm::studio {
namespace {

using nlohmann::json;

std::string num(double v) { return pipeline::format_number(v); }

// A short, printable rendering of a JSON value for error messages.
// Containers are described, never dumped (dump() recurses: a deeply nested body must not
// exhaust the stack).
// Values are written as JSON with every non-ASCII character escaped, so a cut at 40 characters
// can never split a UTF-8 sequence (the message goes back inside a JSON answer).
std::string show(const json& v) {
  if (v.is_array()) return "an array of " + std::to_string(v.size()) + " items";
  if (v.is_object()) return "an object";
  std::string s = v.dump(-1, ' ', true);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

// A member name in a message: as it is when it is plain printable ASCII of at most 40 characters,
// else quoted and escaped like a value ("\u0000x" for a NUL, which would otherwise end what()).
std::string show_key(const std::string& key) {
  const bool plain =
      !key.empty() && key.size() <= 40 && std::all_of(key.begin(), key.end(), [](char c) {
        return c >= 0x20 && c < 0x7f && c != '"' && c != '\\';
      });
  return plain ? key : show(json(key));
}

// ---- field readers: every error names the field ------------------------------------------------

double get_number(const json& v, const std::string& field, double lo, double hi,
                  bool lo_open = false) {
  if (!v.is_number()) throw BadRequest(field + ": expected a number, got " + show(v));
  const double d = v.get<double>();
  const bool ok = std::isfinite(d) && (lo_open ? d > lo : d >= lo) && d <= hi;
  if (!ok) {
    throw BadRequest(field + ": expected a number " +
                     (lo_open ? "above " + num(lo) + " and up to " : "from " + num(lo) + " to ") +
                     num(hi) + ", got " + show(v));
  }
  return d;
}

bool get_bool(const json& v, const std::string& field) {
  if (!v.is_boolean()) throw BadRequest(field + ": expected true or false, got " + show(v));
  return v.get<bool>();
}

const json& get_array(const json& v, const std::string& field) {
  if (!v.is_array()) throw BadRequest(field + ": expected an array, got " + show(v));
  return v;
}

// Rejects members that the format does not have (a typo must not be silently ignored).
void only_keys(const json& obj, const std::string& field, const std::vector<const char*>& keys) {
  if (!obj.is_object())
    throw BadRequest((field.empty() ? std::string("body") : field) + ": expected an object, got " +
                     show(obj));
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; })) {
      throw BadRequest((field.empty() ? "" : field + ".") + show_key(it.key()) + ": unknown field");
    }
  }
}

// ---- controls -----------------------------------------------------------------------------------

control::Stroke parse_stroke(const json& pts, const std::string& field, size_t& total) {
  get_array(pts, field);
  control::Stroke s(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    const json& p = pts[i];
    if (!p.is_array() || p.size() < 2 || p.size() > 3)
      throw BadRequest(f + ": expected [x, y] or [x, y, t], got " + show(p));
    const auto r = static_cast<Eigen::Index>(i);
    s(r, 0) = get_number(p[0], f + "[0]", -1e7, 1e7);
    s(r, 1) = get_number(p[1], f + "[1]", -1e7, 1e7);
    s(r, 2) = p.size() == 3 ? get_number(p[2], f + "[2]", -1e7, 1e7)
                            : std::numeric_limits<double>::quiet_NaN();
    if (++total > kMaxSketchPoints)
      throw BadRequest(field + ": more than " + std::to_string(kMaxSketchPoints) + " points");
  }
  return s;
}

control::Sequence parse_sketch(const json& c) {
  only_keys(c, "control", {"type", "points", "strokes", "sigma"});
  std::vector<control::Stroke> strokes;
  size_t total = 0;
  if (c.contains("points") == c.contains("strokes"))
    throw BadRequest("control.points: give either points or strokes");
  if (c.contains("points")) {
    strokes.push_back(parse_stroke(c["points"], "control.points", total));
  } else {
    const json& ss = get_array(c["strokes"], "control.strokes");
    for (size_t i = 0; i < ss.size(); ++i)
      strokes.push_back(parse_stroke(ss[i], "control.strokes[" + std::to_string(i) + "]", total));
  }
  if (total < 2)
    throw BadRequest(std::string(c.contains("points") ? "control.points" : "control.strokes") +
                     ": need at least 2 points");
  // Times: every point or none, never going back.
  const bool timed = !std::isnan(strokes.front()(0, 2));
  double last = -std::numeric_limits<double>::infinity();
  for (size_t s = 0; s < strokes.size(); ++s) {
    for (Eigen::Index i = 0; i < strokes[s].rows(); ++i) {
      const std::string f = (c.contains("points") ? "control.points["
                                                  : "control.strokes[" + std::to_string(s) + "][") +
                            std::to_string(i) + "]";
      const double t = strokes[s](i, 2);
      if (std::isnan(t) == timed)
        throw BadRequest(f + ": either every point has a time t or none does");
      if (timed && t < last)
        throw BadRequest(f + ": time " + num(t) + " s goes back (previous " + num(last) + " s)");
      if (timed) last = t;
    }
  }
  if (timed) {
    const double duration = last - strokes.front()(0, 2);
    if (duration * kFps > kMaxRequestControlFrames) {
      throw BadRequest("control.points: the sketch lasts " + num(duration) + " s, more than the " +
                       num(kMaxRequestControlFrames / kFps) + " s limit");
    }
  }
  control::SketchOptions so;
  so.fps = kFps;
  so.point_rate = kFps;
  if (c.contains("sigma")) so.sigma = get_number(c["sigma"], "control.sigma", 0.0, 100.0);
  return control::sketch_to_sequence(strokes, so, false, "control");
}

double control_fps(const json& c) {
  return c.contains("fps") ? get_number(c["fps"], "control.fps", 0.1, 1000.0) : kFps;
}

control::Sequence parse_wave(const json& c) {
  only_keys(c, "control", {"type", "values", "fps"});
  if (!c.contains("values")) throw BadRequest("control.values: missing");
  const json& v = get_array(c["values"], "control.values");
  if (v.size() > static_cast<size_t>(kMaxRequestControlFrames) * 10)
    throw BadRequest("control.values: too many values");
  if (v.size() < 2) throw BadRequest("control.values: need at least 2 values");
  control::Sequence s;
  s.kind = "wave";
  s.fps = control_fps(c);
  s.values.resize(static_cast<Eigen::Index>(v.size()), 1);
  for (size_t i = 0; i < v.size(); ++i) {
    s.values(static_cast<Eigen::Index>(i), 0) =
        get_number(v[i], "control.values[" + std::to_string(i) + "]", -1e7, 1e7);
  }
  return s;
}

control::Sequence parse_labels(const json& c) {
  only_keys(c, "control", {"type", "labels", "fps"});
  if (!c.contains("labels")) throw BadRequest("control.labels: missing");
  const json& v = get_array(c["labels"], "control.labels");
  if (v.size() > static_cast<size_t>(kMaxRequestControlFrames) * 10)
    throw BadRequest("control.labels: too many labels");
  if (v.size() < 2) throw BadRequest("control.labels: need at least 2 labels (one per frame)");
  std::vector<int> ids(v.size());
  control::Sequence s;
  s.kind = "labels";
  s.fps = control_fps(c);
  std::map<std::string, int> index;
  for (size_t i = 0; i < v.size(); ++i) {
    std::string name;
    if (v[i].is_string()) {
      name = v[i].get<std::string>();
    } else if (v[i].is_number_integer()) {
      name = std::to_string(v[i].get<long long>());
    } else {
      throw BadRequest("control.labels[" + std::to_string(i) +
                       "]: expected a string or a whole number, got " + show(v[i]));
    }
    if (name.empty() || name.size() > 64)
      throw BadRequest("control.labels[" + std::to_string(i) + "]: expected 1 to 64 characters");
    auto [it, added] = index.emplace(name, static_cast<int>(s.labels.size()));
    if (added) {
      if (s.labels.size() >= 64) throw BadRequest("control.labels: more than 64 distinct labels");
      s.labels.push_back(name);
    }
    ids[i] = it->second;
  }
  s.values = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(v.size()),
                                   static_cast<Eigen::Index>(s.labels.size()));
  for (size_t i = 0; i < ids.size(); ++i) s.values(static_cast<Eigen::Index>(i), ids[i]) = 1.0;
  return s;
}

// ---- options ------------------------------------------------------------------------------------

// The alignment options a page may set, parsed by the library (pipeline::set_option: the same
// ranges and messages as the CLI and Python), plus the studio's own refine and warm.
void parse_options(const json& o, AlignRequest& r) {
  static const std::vector<const char*> kShared = {
      "alpha",     "lambda",     "epsilon",      "loop",        "stages",        "rounds",
      "patch",     "iterations", "normalize",    "schedule",    "precision",     "seconds",
      "foot_lock", "carry_root", "plant_glides", "speed_limit", "library_budget"};
  static const std::vector<const char*> kAllowed = [] {
    std::vector<const char*> k = kShared;
    k.insert(k.end(), {"refine", "warm"});
    return k;
  }();
  only_keys(o, "options", kAllowed);
  for (const char* key : kShared) {
    if (!o.contains(key)) continue;
    try {
      pipeline::set_option(r.options, key, o[key]);
    } catch (const pipeline::OptionError& e) {
      throw BadRequest("options." + e.key() + ": " + e.detail());
    }
  }
  if (o.contains("refine")) r.refine = get_bool(o["refine"], "options.refine");
  if (o.contains("warm")) r.warm = get_bool(o["warm"], "options.warm");
  if (const std::string m = r.options.validate(); !m.empty()) throw BadRequest("options: " + m);
}

// ---- keyframes ----------------------------------------------------------------------------------

align::Constraints parse_keyframes(const json& kf, const Original& orig, const AlignRequest& r) {
  if (kf.is_array() && kf.empty()) return {};
  if (!kf.is_object()) throw BadRequest("keyframes: expected an object, got " + show(kf));
  constexpr size_t kMaxEach = 64;
  for (const char* name : {"soft", "hard", "negative"}) {
    if (kf.contains(name) && kf[name].is_array() && kf[name].size() > kMaxEach) {
      throw BadRequest(std::string("keyframes.") + name + ": more than " +
                       std::to_string(kMaxEach));
    }
  }
  align::Constraints c;
  try {
    c = control::keyframes_from_json(kf, r.control.keyframe_timing(orig.prepared, kFps),
                                     control::KeyframeNames::Studio);
  } catch (const control::KeyframeError& e) {
    throw BadRequest(std::string("keyframes.") + e.what());
  }
  if (const std::string m =
          pipeline::check_constraints(c, orig.prepared, r.control, r.options.align.patch);
      !m.empty()) {
    throw BadRequest("keyframes: " + m);
  }
  return c;
}

}  // namespace

// ---- requests -----------------------------------------------------------------------------------

AlignRequest parse_align_request(const json& body, const Original& original) {
  only_keys(body, "", {"control", "options", "keyframes"});
  if (!body.contains("control")) throw BadRequest("control: missing");
  const json& c = body["control"];
  if (!c.is_object()) throw BadRequest("control: expected an object, got " + show(c));
  if (!c.contains("type") || !c["type"].is_string())
    throw BadRequest("control.type: expected \"sketch\", \"wave\" or \"labels\"");
  AlignRequest r;
  r.options.fps = kFps;
  r.control_type = c["type"].get<std::string>();
  control::Sequence seq;
  if (r.control_type == "sketch") {
    seq = parse_sketch(c);
  } else if (r.control_type == "wave") {
    seq = parse_wave(c);
  } else if (r.control_type == "labels") {
    seq = parse_labels(c);
  } else {
    throw BadRequest("control.type: expected \"sketch\", \"wave\" or \"labels\", got " +
                     show(c["type"]));
  }
  if (body.contains("options")) parse_options(body["options"], r);
  if (r.options.seconds && *r.options.seconds * kFps > kMaxRequestControlFrames) {
    throw BadRequest("options.seconds: expected at most " + num(kMaxRequestControlFrames / kFps) +
                     " s, got " + num(*r.options.seconds));
  }
  // The drawing as the CLI would read the same control from a file (pipeline::prepare_control).
  try {
    r.control = pipeline::prepare_control(seq, r.options, "control");
  } catch (const io::IoError& e) {
    std::string m = e.what();
    if (m.find("too short") != std::string::npos) m += "; draw for longer or set options.seconds";
    throw BadRequest(m);
  }
  if (r.control.frames() > kMaxRequestControlFrames) {
    throw BadRequest("control: " + std::to_string(r.control.frames()) + " frames at " + num(kFps) +
                     " fps, more than the limit of " + std::to_string(kMaxRequestControlFrames));
  }
  if (body.contains("keyframes") && !body["keyframes"].is_null())
    r.constraints = parse_keyframes(body["keyframes"], original, r);
  r.preview = pipeline::preview_options(r.options.align);
  return r;
}

}  // namespace mamm::studio
