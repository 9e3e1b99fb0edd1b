#include "studio_core.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "mamm/align/metrics.hpp"
#include "mamm/control/sketch.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"
#include "mamm/patch/patches.hpp"

namespace mamm::studio {
namespace {

using nlohmann::json;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

double round4(double v) { return std::round(v * 1e4) / 1e4; }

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
  const bool plain = !key.empty() && key.size() <= 40 && std::all_of(key.begin(), key.end(), [](char c) {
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

int get_int(const json& v, const std::string& field, int lo, int hi) {
  if (!v.is_number()) throw BadRequest(field + ": expected a whole number, got " + show(v));
  const double d = v.get<double>();
  if (!std::isfinite(d) || d != std::floor(d))
    throw BadRequest(field + ": expected a whole number, got " + show(v));
  if (d < lo || d > hi)
    throw BadRequest(field + ": expected a whole number from " + std::to_string(lo) + " to " +
                     std::to_string(hi) + ", got " + show(v));
  return static_cast<int>(d);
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
void only_keys(const json& obj, const std::string& field, std::initializer_list<const char*> keys) {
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
    if (duration * kFps > kMaxControlFrames) {
      throw BadRequest("control.points: the sketch lasts " + num(duration) + " s, more than the " +
                       num(kMaxControlFrames / kFps) + " s limit");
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
  if (v.size() > static_cast<size_t>(kMaxControlFrames) * 10)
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
  if (v.size() > static_cast<size_t>(kMaxControlFrames) * 10)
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

void parse_options(const json& o, AlignRequest& r, std::optional<double>& seconds) {
  only_keys(o, "options",
            {"alpha", "lambda", "epsilon", "loop", "stages", "rounds", "patch", "iterations",
             "normalize", "seconds", "refine", "warm"});
  align::AlignOptions& a = r.options;
  if (o.contains("alpha")) a.alpha = get_number(o["alpha"], "options.alpha", 0.0, 1.0);
  if (o.contains("lambda")) {
    if (o["lambda"].is_string() && (o["lambda"] == "inf" || o["lambda"] == "infinity")) {
      a.lambda = std::numeric_limits<double>::infinity();
    } else {
      a.lambda = get_number(o["lambda"], "options.lambda", 0.0, 1e6);
    }
  }
  if (o.contains("epsilon"))
    a.epsilon = get_number(o["epsilon"], "options.epsilon", 0.0, 1e6, true);
  if (o.contains("loop")) a.loop = get_bool(o["loop"], "options.loop");
  if (o.contains("stages")) a.stages = get_int(o["stages"], "options.stages", 1, 12);
  if (o.contains("rounds")) a.rounds = get_int(o["rounds"], "options.rounds", 1, 100);
  if (o.contains("patch")) {
    a.patch = get_int(o["patch"], "options.patch", 3, 61);
    if (a.patch % 2 == 0)
      throw BadRequest("options.patch: expected an odd number, got " + std::to_string(a.patch));
  }
  if (o.contains("iterations"))
    a.solver_iterations = get_int(o["iterations"], "options.iterations", 1, 1000);
  if (o.contains("normalize")) {
    const json& n = o["normalize"];
    if (n == "max") {
      a.normalize = align::Normalization::Max;
    } else if (n == "mean") {
      a.normalize = align::Normalization::Mean;
    } else {
      throw BadRequest("options.normalize: expected \"max\" or \"mean\", got " + show(n));
    }
  }
  if (o.contains("seconds") && !o["seconds"].is_null())
    seconds = get_number(o["seconds"], "options.seconds", 0.5, kMaxControlFrames / kFps);
  if (o.contains("refine")) r.refine = get_bool(o["refine"], "options.refine");
  if (o.contains("warm")) r.warm = get_bool(o["warm"], "options.warm");
  if (const std::string m = a.validate(); !m.empty()) throw BadRequest("options: " + m);
}

// ---- keyframes ----------------------------------------------------------------------------------

struct TimeMap {
  int frames_drawn = 1;  // control frames before stretching
  int frames = 1;        // after
  // Control frame of a time in seconds on the control's own clock (0 = its first sample).
  int frame_of_time(double t) const {
    const double f = t * kFps;
    const double scaled = frames_drawn > 1 ? f * (frames - 1) / (frames_drawn - 1) : 0.0;
    return static_cast<int>(std::lround(scaled));
  }
};

int parse_control_frame(const json& k, const std::string& f, const TimeMap& tm) {
  if (k.contains("control_frame"))
    return get_int(k["control_frame"], f + ".control_frame", 0, tm.frames - 1);
  if (k.contains("time")) {
    const int cf = tm.frame_of_time(get_number(k["time"], f + ".time", 0.0, 1e6));
    if (cf > tm.frames - 1) throw BadRequest(f + ".time: past the control's end");
    return cf;
  }
  throw BadRequest(f + ": needs control_frame or time");
}

align::Constraints parse_keyframes(const json& kf, const Original& orig, const AlignRequest& r,
                                   const TimeMap& tm) {
  align::Constraints c;
  if (kf.is_array() && kf.empty()) return c;
  only_keys(kf, "keyframes", {"soft", "hard", "negative"});
  const int fx = static_cast<int>(orig.X.rows());
  const int dims = r.control.dims();
  constexpr size_t kMaxEach = 64;
  auto list = [&](const char* name) -> const json& {
    static const json empty = json::array();
    if (!kf.contains(name)) return empty;
    const json& a = get_array(kf[name], std::string("keyframes.") + name);
    if (a.size() > kMaxEach)
      throw BadRequest(std::string("keyframes.") + name + ": more than " +
                       std::to_string(kMaxEach));
    return a;
  };
  const json& soft = list("soft");
  for (size_t i = 0; i < soft.size(); ++i) {
    const std::string f = "keyframes.soft[" + std::to_string(i) + "]";
    const json& k = soft[i];
    only_keys(k, f, {"frame", "point", "value", "control_frame", "time", "weight"});
    align::SoftKeyframe s;
    if (!k.contains("frame")) throw BadRequest(f + ".frame: missing");
    s.frame = get_int(k["frame"], f + ".frame", 0, fx - 1);
    if (k.contains("weight")) s.weight = get_number(k["weight"], f + ".weight", 0.0, 100.0, true);
    const int given = static_cast<int>(k.contains("point")) +
                      static_cast<int>(k.contains("value")) +
                      static_cast<int>(k.contains("control_frame") || k.contains("time"));
    if (given != 1)
      throw BadRequest(f + ": needs exactly one of point, value, control_frame or time");
    if (k.contains("point") || k.contains("value")) {
      const bool point = k.contains("point");
      const std::string ff = f + (point ? ".point" : ".value");
      if (point && r.control_type != "sketch")
        throw BadRequest(ff + ": canvas points apply to sketch controls only");
      const json& v = get_array(point ? k["point"] : k["value"], ff);
      if (static_cast<int>(v.size()) != dims) {
        throw BadRequest(ff + ": expected " + std::to_string(dims) + " numbers, got " +
                         std::to_string(v.size()));
      }
      s.control_value.resize(dims);
      for (int d = 0; d < dims; ++d)
        s.control_value[d] =
            get_number(v[static_cast<size_t>(d)], ff + "[" + std::to_string(d) + "]", -1e7, 1e7);
      if (point && r.control.offset.size() == dims) {
        s.control_value =
            ((s.control_value.transpose() - r.control.offset) * r.control.scale).transpose();
      }
    } else {
      s.control_frame = parse_control_frame(k, f, tm);
    }
    c.soft.push_back(std::move(s));
  }
  const json& hard = list("hard");
  for (size_t i = 0; i < hard.size(); ++i) {
    const std::string f = "keyframes.hard[" + std::to_string(i) + "]";
    const json& k = hard[i];
    only_keys(k, f, {"frame", "control_frame", "time"});
    align::HardKeyframe h;
    if (!k.contains("frame")) throw BadRequest(f + ".frame: missing");
    h.frame = get_int(k["frame"], f + ".frame", 0, fx - 1);
    h.control_frame = parse_control_frame(k, f, tm);
    for (size_t j = 0; j < c.hard.size(); ++j) {
      if (c.hard[j].control_frame == h.control_frame) {
        throw BadRequest(f + ": control frame " + std::to_string(h.control_frame) +
                         " is already keyed by keyframes.hard[" + std::to_string(j) + "]");
      }
    }
    c.hard.push_back(h);
  }
  const json& neg = list("negative");
  for (size_t i = 0; i < neg.size(); ++i) {
    const std::string f = "keyframes.negative[" + std::to_string(i) + "]";
    const json& k = neg[i];
    only_keys(k, f, {"first", "last"});
    if (!k.contains("first") || !k.contains("last")) throw BadRequest(f + ": needs first and last");
    align::NegativeKeyframe n;
    n.first = get_int(k["first"], f + ".first", 0, fx - 1);
    n.last = get_int(k["last"], f + ".last", 0, fx - 1);
    if (n.last < n.first)
      throw BadRequest(f + ".last: " + std::to_string(n.last) + " is before first " +
                       std::to_string(n.first));
    c.negative.push_back(n);
  }
  // Negative ranges must leave at least a few whole patches of the original usable.
  if (!c.negative.empty()) {
    std::vector<char> banned(static_cast<size_t>(fx), 0);
    for (const auto& n : c.negative)
      std::fill(banned.begin() + n.first, banned.begin() + n.last + 1, 1);
    int run = 0, best = 0;
    for (char b : banned) best = std::max(best, run = b ? 0 : run + 1);
    if (best < r.options.patch + 2) {
      throw BadRequest("keyframes.negative: the ranges leave no " +
                       std::to_string(r.options.patch + 2) + " consecutive original frames to use");
    }
  }
  if (const std::string m = c.validate(fx, r.control.frames(), dims); !m.empty())
    throw BadRequest("keyframes: " + m);
  return c;
}

// Maps frame f of a sequence of n frames to its nearest frame after resampling to m frames.
int map_frame(int f, int n, int m) {
  const double pos = (f + 0.5) * m / static_cast<double>(n) - 0.5;
  return std::clamp(static_cast<int>(std::lround(pos)), 0, m - 1);
}

}  // namespace

// ---- the original -------------------------------------------------------------------------------

json positions_json(const motion::Motion& m) {
  const Eigen::MatrixXd P = motion::forward_kinematics(m);
  const Eigen::MatrixXd E = motion::end_site_positions(m);
  json names = json::array(), parents = json::array(), end_parents = json::array();
  for (int j = 0; j < m.joints(); ++j) {
    names.push_back(m.skeleton.joints[j].name);
    parents.push_back(m.skeleton.joints[j].parent);
    if (m.skeleton.joints[j].end_site) end_parents.push_back(j);
  }
  json frames = json::array();
  for (int f = 0; f < m.frames(); ++f) {
    std::vector<double> row;
    row.reserve(static_cast<size_t>(P.cols() + E.cols()));
    for (Eigen::Index c = 0; c < P.cols(); ++c) row.push_back(round4(P(f, c)));
    for (Eigen::Index c = 0; c < E.cols(); ++c) row.push_back(round4(E(f, c)));
    frames.push_back(std::move(row));
  }
  return {{"fps", m.fps},
          {"frame_count", m.frames()},
          {"joints", {{"names", names}, {"parents", parents}}},
          {"end_sites", {{"parents", end_parents}}},
          {"extent", m.skeleton.rest_extent()},
          {"frames", std::move(frames)}};
}

std::shared_ptr<const Original> make_original(const std::string& bvh_text,
                                              const std::string& name) {
  auto o = std::make_shared<Original>();
  o->name = name;
  const motion::Motion src = io::parse_bvh(bvh_text, name);
  if (const std::string v = src.skeleton.validate(); !v.empty()) throw io::IoError(name, 0, v);
  if (src.frames() < 2)
    throw io::IoError(
        name, 0, "has " + std::to_string(src.frames()) + " frame(s); the studio needs a motion");
  o->source_frames = src.frames();
  o->source_fps = src.fps;
  motion::Motion m = motion::resample(src, kFps);
  const align::AlignOptions defaults;
  o->trimmed = motion::leading_outliers(m);
  if (m.frames() - o->trimmed < 2 * defaults.patch) {
    throw io::IoError(name, 0,
                      "too short: " + std::to_string(m.frames()) + " frames at " + num(kFps) +
                          " fps, need at least " + std::to_string(2 * defaults.patch + o->trimmed));
  }
  o->motion = motion::drop_leading(m, o->trimmed);
  o->layout = motion::feature_layout(o->motion);
  o->X = motion::encode(o->motion, o->layout);
  if (!o->X.allFinite())
    throw io::IoError(name, 0, "the motion's values give NaN or infinite features");
  json j = positions_json(o->motion);
  j["name"] = name;
  j["source"] = {{"frames", o->source_frames}, {"fps", o->source_fps}, {"trimmed", o->trimmed}};
  o->json = j.dump();
  o->quality_ref = align::quality_reference(o->X, align::AlignOptions{}.patch);
  return o;
}

// ---- requests -----------------------------------------------------------------------------------

AlignRequest parse_align_request(const json& body, const Original& original) {
  only_keys(body, "", {"control", "options", "keyframes"});
  if (!body.contains("control")) throw BadRequest("control: missing");
  const json& c = body["control"];
  if (!c.is_object()) throw BadRequest("control: expected an object, got " + show(c));
  if (!c.contains("type") || !c["type"].is_string())
    throw BadRequest("control.type: expected \"sketch\", \"wave\" or \"labels\"");
  AlignRequest r;
  r.control_type = c["type"].get<std::string>();
  if (r.control_type == "sketch") {
    r.control = parse_sketch(c);
  } else if (r.control_type == "wave") {
    r.control = control::resample(parse_wave(c), kFps);
  } else if (r.control_type == "labels") {
    r.control = control::resample(parse_labels(c), kFps);
  } else {
    throw BadRequest("control.type: expected \"sketch\", \"wave\" or \"labels\", got " +
                     show(c["type"]));
  }
  std::optional<double> seconds;
  if (body.contains("options")) parse_options(body["options"], r, seconds);
  TimeMap tm;
  tm.frames_drawn = r.control.frames();
  if (seconds)
    r.control =
        control::stretch(r.control, std::max(1, static_cast<int>(std::lround(*seconds * kFps))));
  tm.frames = r.control.frames();
  if (r.control.frames() > kMaxControlFrames) {
    throw BadRequest("control: " + std::to_string(r.control.frames()) + " frames at " + num(kFps) +
                     " fps, more than the limit of " + std::to_string(kMaxControlFrames));
  }
  if (r.control.frames() < r.options.patch + 1) {
    throw BadRequest("control: " + std::to_string(r.control.frames()) + " frames at " + num(kFps) +
                     " fps (" + num(r.control.duration()) + " s), need at least " +
                     std::to_string(r.options.patch + 1) +
                     "; draw for longer or set options.seconds");
  }
  if (!r.control.values.allFinite()) throw BadRequest("control: the values give NaN or infinity");
  if (body.contains("keyframes") && !body["keyframes"].is_null())
    r.constraints = parse_keyframes(body["keyframes"], original, r, tm);
  r.preview = preview_options(r.options);
  return r;
}

align::AlignOptions preview_options(const align::AlignOptions& full) {
  align::AlignOptions p = full;
  p.stages = std::min(full.stages, 2);
  p.rounds = std::min(full.rounds, 4);
  p.solver_iterations = std::min(full.solver_iterations, 15);
  return p;
}

// ---- suggestions --------------------------------------------------------------------------------

std::vector<Suggestion> suggest_keyframes(const Eigen::MatrixXd& plan, int frames_y, int frames_x,
                                          const align::AlignOptions& opt, int count) {
  std::vector<Suggestion> all;
  const patch::PatchSpec sy{opt.patch, opt.loop};
  const patch::PatchSpec sx{opt.patch, false};
  if (plan.rows() == 0 || plan.cols() == 0) return {};
  for (Eigen::Index r = 0; r < plan.rows(); ++r) {
    const double total = plan.row(r).sum();
    if (!(total > 0)) continue;
    double h = 0.0;
    Eigen::Index best = 0;
    for (Eigen::Index c = 0; c < plan.cols(); ++c) {
      const double p = plan(r, c) / total;
      if (p > 0) h -= p * std::log(p);
      if (plan(r, c) > plan(r, best)) best = c;
    }
    Suggestion s;
    s.control_frame =
        std::clamp(sy.frame(static_cast<int>(r), opt.patch / 2, frames_y), 0, frames_y - 1);
    s.frame =
        std::clamp(sx.frame(static_cast<int>(best), opt.patch / 2, frames_x), 0, frames_x - 1);
    s.entropy = h;
    all.push_back(s);
  }
  std::sort(all.begin(), all.end(), [](const Suggestion& a, const Suggestion& b) {
    return a.entropy != b.entropy ? a.entropy > b.entropy : a.control_frame < b.control_frame;
  });
  std::vector<Suggestion> out;
  for (const Suggestion& s : all) {
    if (static_cast<int>(out.size()) >= count) break;
    const bool near = std::any_of(out.begin(), out.end(), [&](const Suggestion& o) {
      return std::abs(o.control_frame - s.control_frame) < opt.patch;
    });
    if (!near) out.push_back(s);
  }
  return out;
}

// ---- one alignment ------------------------------------------------------------------------------

bool run_alignment(const Original& orig, const AlignRequest& req,
                   const align::AlignOptions& options, bool final,
                   const align::ProgressCallback& progress, AlignOutput& out,
                   const align::WarmStart* warm) {
  const Eigen::MatrixXd& Y = req.control.values;
  const int fy = static_cast<int>(Y.rows());
  const int fx = static_cast<int>(orig.X.rows());
  // A preview aligns sequences 3x shorter (what the library's coarse stages see), then upsamples.
  const int down = final ? 1 : 3;
  const int gx = std::max(fx / down, 2 * options.patch);
  const int gy = std::max(fy / down, options.patch + 1);
  const bool scaled = gx < fx && gy < fy;
  Eigen::MatrixXd Xa = scaled ? align::resample_frames(orig.X, gx, false) : orig.X;
  Eigen::MatrixXd Ya = scaled ? align::resample_frames(Y, gy, options.loop) : Y;
  align::Constraints cons = req.constraints;
  if (scaled) {
    for (auto& s : cons.soft) {
      s.frame = map_frame(s.frame, fx, gx);
      if (s.control_frame >= 0) s.control_frame = map_frame(s.control_frame, fy, gy);
    }
    std::vector<align::HardKeyframe> hard;
    for (auto h : cons.hard) {
      h.frame = map_frame(h.frame, fx, gx);
      h.control_frame = map_frame(h.control_frame, fy, gy);
      if (std::none_of(hard.begin(), hard.end(),
                       [&](const auto& o) { return o.control_frame == h.control_frame; }))
        hard.push_back(h);
    }
    cons.hard = hard;
    for (auto& n : cons.negative) {
      n.first = map_frame(n.first, fx, gx);
      n.last = map_frame(n.last, fx, gx);
    }
  }
  const align::AlignResult r = final && warm != nullptr
                                   ? align::realign(Xa, Ya, *warm, options, cons, progress)
                                   : align::align(Xa, Ya, options, cons, progress);
  if (r.status == align::AlignStatus::Cancelled) return false;
  if (!r.ok())
    throw std::runtime_error(std::string("alignment failed (") + align::to_string(r.status) +
                             "): " + r.message);
  Eigen::MatrixXd features = scaled ? align::resample_frames(r.output, fy, options.loop) : r.output;
  if (!final) {
    // Pin hard keyframes exactly, as the full schedule does.
    for (const auto& h : req.constraints.hard) features.row(h.control_frame) = orig.X.row(h.frame);
  }
  const motion::Motion m = motion::decode(features, orig.layout, orig.motion);
  out.bvh = io::format_bvh(m);
  out.frames = m.frames();
  out.seconds = r.seconds;
  out.warm_started = r.warm_started;
  if (final) {
    out.plan = r.plan;
    out.control = Y;
  }

  json j = positions_json(m);
  j["final"] = final;
  j["control"] = {{"type", req.control_type}, {"frames", fy}, {"dims", req.control.dims()}};
  j["align_seconds"] = r.seconds;
  j["stages"] = r.stages.size();
  j["warm_started"] = r.warm_started;
  // Per output frame: the original frame its plan row weighs most.
  const patch::PatchSpec sy{options.patch, options.loop};
  const int gpy = static_cast<int>(r.plan.rows());
  json matches = json::array();
  for (int f = 0; f < fy; ++f) {
    const int g = scaled ? map_frame(f, fy, gy) : f;
    const int row =
        std::clamp(sy.patch_at(g, static_cast<int>(Ya.rows())), 0, std::max(gpy - 1, 0));
    Eigen::Index best = 0;
    if (gpy > 0) r.plan.row(row).maxCoeff(&best);
    const int frame =
        std::clamp(static_cast<int>(best) + options.patch / 2, 0, static_cast<int>(Xa.rows()) - 1);
    matches.push_back(scaled ? map_frame(frame, gx, fx) : frame);
  }
  j["matches"] = std::move(matches);
  json sugg = json::array();
  for (const Suggestion& s : suggest_keyframes(r.plan, static_cast<int>(Ya.rows()),
                                               static_cast<int>(Xa.rows()), options)) {
    const int cf = scaled ? map_frame(s.control_frame, gy, fy) : s.control_frame;
    const int of = scaled ? map_frame(s.frame, gx, fx) : s.frame;
    json e = {{"control_frame", cf}, {"time", cf / kFps}, {"frame", of}, {"entropy", s.entropy}};
    if (req.control_type == "sketch" && req.control.offset.size() == 2) {
      const Eigen::RowVectorXd p = Y.row(cf) / req.control.scale + req.control.offset;
      e["point"] = {round4(p[0]), round4(p[1])};
    }
    sugg.push_back(std::move(e));
  }
  j["suggestions"] = std::move(sugg);
  if (final) {
    const align::Quality q =
        options.patch == orig.quality_ref.patch
            ? align::quality(orig.quality_ref, r.output, Y, options.loop)
            : align::quality(orig.X, r.output, Y, options.patch, options.loop);
    j["quality"] = {{"structure", q.structure},
                    {"spread", q.spread},
                    {"fidelity", q.fidelity},
                    {"static", q.static_frames},
                    {"jitter", q.jitter}};
  }
  out.json = j.dump();
  return true;
}

}  // namespace mamm::studio
