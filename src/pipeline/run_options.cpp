#include "mamm/pipeline/run_options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>

#include "mamm/pipeline/format_number.hpp"
#include "mamm/pipeline/library_schedule.hpp"

namespace mamm::pipeline {
namespace {

using nlohmann::json;

// Numbers in messages.
const auto num = format_number;

// A value in a message: numbers as numbers, strings quoted (at most 40 characters, printable
// ASCII only), containers described, never dumped.
std::string shown(const json& v) {
  if (v.is_number()) return num(v.get<double>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_null()) return "null";
  if (v.is_array()) return "an array";
  if (v.is_object()) return "an object";
  std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  for (char& c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  }
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return "'" + s + "'";
}

// A JSON number, or a string that is entirely one number ("0.5", "1e-3", "inf").
std::optional<double> as_number(const json& v) {
  if (v.is_number()) return v.get<double>();
  if (!v.is_string()) return std::nullopt;
  const std::string s = v.get<std::string>();
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0])) != 0) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(s.c_str(), &end);
  if (*end != '\0') return std::nullopt;
  return d;
}

std::optional<bool> as_bool(const json& v) {
  if (v.is_boolean()) return v.get<bool>();
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "true" || s == "on" || s == "1") return true;
    if (s == "false" || s == "off" || s == "0") return false;
  }
  return std::nullopt;
}

std::optional<std::string> as_text(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  return std::nullopt;
}

// lo <= v <= hi (lo < v with lo_open).
double number_in(const json& v, const std::string& key, double lo, double hi,
                 bool lo_open = false) {
  const std::optional<double> d = as_number(v);
  const bool ok = d && std::isfinite(*d) && (lo_open ? *d > lo : *d >= lo) && *d <= hi;
  if (!ok) {
    throw OptionError(
        key, "expected a number " +
                 (lo_open ? "above " + num(lo) + " and up to " : "from " + num(lo) + " to ") +
                 num(hi) + ", got " + shown(v));
  }
  return *d;
}

int whole_in(const json& v, const std::string& key, int lo, int hi) {
  const std::optional<double> d = as_number(v);
  if (!d || !std::isfinite(*d) || *d != std::floor(*d) || *d < lo || *d > hi) {
    throw OptionError(key, "expected a whole number from " + std::to_string(lo) + " to " +
                               std::to_string(hi) + ", got " + shown(v));
  }
  return static_cast<int>(*d);
}

bool boolean(const json& v, const std::string& key) {
  const std::optional<bool> b = as_bool(v);
  if (!b) throw OptionError(key, "expected true or false, got " + shown(v));
  return *b;
}

SecondsRange seconds_range(const json& v, const std::string& key) {
  std::optional<SecondsRange> r;
  if (v.is_array() && v.size() == 2 && v[0].is_number() && v[1].is_number()) {
    const SecondsRange candidate{v[0].get<double>(), v[1].get<double>()};
    if (candidate.start >= 0 && candidate.end > candidate.start && std::isfinite(candidate.end))
      r = candidate;
  } else if (v.is_string()) {
    r = parse_seconds_range(v.get<std::string>());
  }
  if (!r) throw OptionError(key, "expected S0:S1 in seconds with 0 <= S0 < S1, got " + shown(v));
  return *r;
}

// An optional option: null clears it, anything else is parsed by `parse`.
template <class T, class Parse>
void set_or_clear(std::optional<T>& member, const json& v, Parse parse) {
  if (v.is_null()) {
    member.reset();
  } else {
    member = parse();
  }
}

struct Entry {
  OptionInfo info;
  std::function<void(RunOptions&, const json&, const std::string&)> set;
  std::function<json(const RunOptions&)> get;
};

const std::vector<Entry>& entries() {
  static const std::vector<Entry> table = [] {
    const RunOptions defaults;
    const align::AlignOptions& a = defaults.align;
    std::vector<Entry> table_;
    auto add = [&](std::string key, std::string value, std::string help, auto set, auto get) {
      table_.push_back({{std::move(key), std::move(value), std::move(help)}, set, get});
    };
    using R = RunOptions;
    add(
        "alpha", "A", "GW weight vs. fidelity to the original, 0..1 (default " + num(a.alpha) + ")",
        [](R& o, const json& v, const std::string& k) {
          o.align.alpha = number_in(v, k, 0.0, 1.0);
        },
        [](const R& o) { return json(o.align.alpha); });
    add(
        "lambda", "L",
        "weight of the soft column marginal, 0..1e6, 'inf' for balanced (default " + num(a.lambda) +
            ")",
        [](R& o, const json& v, const std::string& k) {
          const std::optional<double> d = as_number(v);
          const bool inf =
              (v.is_string() && (v == "inf" || v == "infinity")) || (d && std::isinf(*d) && *d > 0);
          o.align.lambda =
              inf ? std::numeric_limits<double>::infinity() : number_in(v, k, 0.0, 1e6);
        },
        [](const R& o) { return std::isinf(o.align.lambda) ? json("inf") : json(o.align.lambda); });
    add(
        "epsilon", "E",
        "entropy weight per control patch, above 0 and up to 1e6 (default " + num(a.epsilon) + ")",
        [](R& o, const json& v, const std::string& k) {
          o.align.epsilon = number_in(v, k, 0.0, 1e6, true);
        },
        [](const R& o) { return json(o.align.epsilon); });
    add(
        "stages", "N", "coarse-to-fine stages, 1..12 (default " + std::to_string(a.stages) + ")",
        [](R& o, const json& v, const std::string& k) { o.align.stages = whole_in(v, k, 1, 12); },
        [](const R& o) { return json(o.align.stages); });
    add(
        "rounds", "M",
        "extract-solve-blend rounds per stage, 1..1000 (default " + std::to_string(a.rounds) + ")",
        [](R& o, const json& v, const std::string& k) { o.align.rounds = whole_in(v, k, 1, 1000); },
        [](const R& o) { return json(o.align.rounds); });
    add(
        "patch", "P", "frames per patch, odd, 3..61 (default " + std::to_string(a.patch) + ")",
        [](R& o, const json& v, const std::string& k) {
          const int p = whole_in(v, k, 3, 61);
          if (p % 2 == 0) throw OptionError(k, "expected an odd number, got " + std::to_string(p));
          o.align.patch = p;
        },
        [](const R& o) { return json(o.align.patch); });
    add(
        "iterations", "K",
        "mirror-descent iterations per solve, 1..10000 (default " +
            std::to_string(a.solver_iterations) + ")",
        [](R& o, const json& v, const std::string& k) {
          o.align.solver_iterations = whole_in(v, k, 1, 10000);
        },
        [](const R& o) { return json(o.align.solver_iterations); });
    add(
        "normalize", "max|mean",
        std::string("patch-distance normalisation (default ") + align::to_string(a.normalize) + ")",
        [](R& o, const json& v, const std::string& k) {
          const auto t = as_text(v);
          const auto n = t ? align::parse_normalization(*t) : std::nullopt;
          if (!n) throw OptionError(k, "expected max or mean, got " + shown(v));
          o.align.normalize = *n;
        },
        [](const R& o) { return json(align::to_string(o.align.normalize)); });
    add(
        "loop", "",
        "make the output an infinite loop: circular patches, seamless root motion (default off)",
        [](R& o, const json& v, const std::string& k) { o.align.loop = boolean(v, k); },
        [](const R& o) { return json(o.align.loop); });
    add(
        "schedule", "fast|exact|library",
        std::string("fast (low-rank GW, plan reuse; above ") + std::to_string(kLibraryAutoFrames) +
            " original frames it switches to library), the paper's exact schedule, or library "
            "(align to library_budget frames selected from a large library) (default " +
            align::to_string(a.schedule) + ")",
        [](R& o, const json& v, const std::string& k) {
          const auto t = as_text(v);
          const auto s = t ? align::parse_schedule(*t) : std::nullopt;
          if (!s) throw OptionError(k, "expected fast, exact or library, got " + shown(v));
          o.align.schedule = *s;
        },
        [](const R& o) { return json(align::to_string(o.align.schedule)); });
    add(
        "library_budget", "N",
        "library schedule: frames of the library the alignment keeps, 200..100000 (default " +
            std::to_string(a.library_budget) + ")",
        [](R& o, const json& v, const std::string& k) {
          o.align.library_budget = whole_in(v, k, 200, 100000);
        },
        [](const R& o) { return json(o.align.library_budget); });
    add(
        "precision", "auto|single|double",
        std::string("the solver's floating point: auto is single with the fast schedule, double "
                    "with the exact one (default ") +
            align::to_string(a.precision) + ")",
        [](R& o, const json& v, const std::string& k) {
          const auto t = as_text(v);
          const auto p = t ? align::parse_precision(*t) : std::nullopt;
          if (!p) throw OptionError(k, "expected auto, single or double, got " + shown(v));
          o.align.precision = *p;
        },
        [](const R& o) { return json(o.align.single_precision() ? "single" : "double"); });
    add(
        "threads", "N",
        "alignment threads (solver, W cost, blend, set-up), 1..64, or 0 for one per core (here " +
            std::to_string(a.thread_count()) +
            "); the output is bit-identical for any count (default 0)",
        [](R& o, const json& v, const std::string& k) { o.align.threads = whole_in(v, k, 0, 64); },
        [](const R& o) { return json(o.align.thread_count()); });
    add(
        "rank_x", "R",
        "fast schedule: rank of the factors of D_X, 1..256 (default " + std::to_string(a.rank_x) +
            ")",
        [](R& o, const json& v, const std::string& k) { o.align.rank_x = whole_in(v, k, 1, 256); },
        [](const R& o) { return json(o.align.rank_x); });
    add(
        "rank_y", "R",
        "fast schedule: rank of the factors of D_Y, 1..256 (default " + std::to_string(a.rank_y) +
            ")",
        [](R& o, const json& v, const std::string& k) { o.align.rank_y = whole_in(v, k, 1, 256); },
        [](const R& o) { return json(o.align.rank_y); });
    add(
        "pca_dims", "N",
        "fast schedule: principal coordinates of the original's frames, 1..1024 (default " +
            std::to_string(a.pca_dims) + ")",
        [](R& o, const json& v, const std::string& k) {
          o.align.pca_dims = whole_in(v, k, 1, 1024);
        },
        [](const R& o) { return json(o.align.pca_dims); });
    add(
        "fps", "F",
        "working rate of the original, the control and the output, 1..1000 (default " +
            num(defaults.fps) + ")",
        [](R& o, const json& v, const std::string& k) { o.fps = number_in(v, k, 1.0, 1000.0); },
        [](const R& o) { return json(o.fps); });
    add(
        "trim", "auto|none|N",
        "leading outlier frames of the original to drop (a T-pose): auto, none or a count (default "
        "auto)",
        [](R& o, const json& v, const std::string& k) {
          if (v == "auto") {
            o.trim = -1;
          } else if (v == "none" || v.is_null()) {
            o.trim = 0;
          } else {
            const std::optional<double> d = as_number(v);
            if (!d || *d != std::floor(*d) || *d < 0 || *d > 1000000) {
              throw OptionError(
                  k, "expected auto, none or a frame count from 0 to 1000000, got " + shown(v));
            }
            o.trim = static_cast<int>(*d);
          }
        },
        [](const R& o) {
          return o.trim < 0    ? json("auto")
                 : o.trim == 0 ? json("none")
                               : json(std::to_string(o.trim));
        });
    add(
        "range", "S0:S1", "use only seconds S0 to S1 of the original (default: all of it)",
        [](R& o, const json& v, const std::string& k) {
          set_or_clear(o.range, v, [&] { return seconds_range(v, k); });
        },
        [](const R& o) { return o.range ? json(to_string(*o.range)) : json(nullptr); });
    add(
        "control_type", "T",
        "wave, labels, motion, matrix, sketch or audio (default: from the file)",
        [](R& o, const json& v, const std::string& k) {
          if (v.is_null()) {
            o.control_type.reset();
            return;
          }
          const auto t = as_text(v);
          try {
            if (!t) throw std::invalid_argument("");
            o.control_type = control::parse_kind(*t);
          } catch (const std::invalid_argument&) {
            throw OptionError(
                k, "expected wave, labels, matrix, motion, sketch or audio, got " + shown(v));
          }
        },
        [](const R& o) {
          return o.control_type ? json(control::to_string(*o.control_type)) : json(nullptr);
        });
    add(
        "control_fps", "F",
        "rate of a control stored as plain CSV, labels or untimed sketch points, 0.001..10000 "
        "(default: the working rate)",
        [](R& o, const json& v, const std::string& k) {
          set_or_clear(o.control_fps, v, [&] { return number_in(v, k, 0.001, 10000.0); });
        },
        [](const R& o) { return o.control_fps ? json(*o.control_fps) : json(nullptr); });
    add(
        "sigma", "S",
        "sketches: Gaussian smoothing in frames, 0..1000 (default " + num(defaults.sigma) + ")",
        [](R& o, const json& v, const std::string& k) { o.sigma = number_in(v, k, 0.0, 1000.0); },
        [](const R& o) { return json(o.sigma); });
    add(
        "standardize", "",
        "audio: standardise each MFCC coefficient to zero mean and unit variance (default off)",
        [](R& o, const json& v, const std::string& k) { o.standardize = boolean(v, k); },
        [](const R& o) { return json(o.standardize); });
    add(
        "control_range", "S0:S1",
        "use only seconds S0 to S1 of the control (audio: only they are decoded; default: all of "
        "it)",
        [](R& o, const json& v, const std::string& k) {
          set_or_clear(o.control_range, v, [&] { return seconds_range(v, k); });
        },
        [](const R& o) {
          return o.control_range ? json(to_string(*o.control_range)) : json(nullptr);
        });
    add(
        "seconds", "S", "stretch the control to S seconds, 0.1..36000 (default: its own length)",
        [](R& o, const json& v, const std::string& k) {
          set_or_clear(o.seconds, v, [&] { return number_in(v, k, 0.1, 36000.0); });
        },
        [](const R& o) { return o.seconds ? json(*o.seconds) : json(nullptr); });
    add(
        "up", "auto|x|y|z|-x|-y|-z",
        "the original's up axis (default auto: read from the file, Y for CMU files, Z for Blender "
        "exports)",
        [](R& o, const json& v, const std::string& k) {
          const auto t = as_text(v);
          const std::string text = t ? *t : std::string();
          if (v.is_null() || text == "auto") {
            o.up.reset();
            return;
          }
          const bool negative = !text.empty() && text[0] == '-';
          const std::string name =
              negative || (!text.empty() && text[0] == '+') ? text.substr(1) : text;
          if (name.size() != 1 || (name[0] != 'x' && name[0] != 'y' && name[0] != 'z')) {
            throw OptionError(k, "expected auto, x, y, z, -x, -y or -z, got " + shown(v));
          }
          o.up = motion::UpAxis{name[0] - 'x', !negative};
        },
        [](const R& o) {
          if (!o.up) return json("auto");
          return json(std::string(o.up->positive ? "" : "-") + static_cast<char>('x' + o.up->axis));
        });
    add(
        "foot_lock", "on|off",
        "hold planted feet still with a two-bone IK on each leg, lift swinging feet that skim "
        "the floor to the original's clearance, and keep every foot above the lowest the "
        "original's feet reach (default on)",
        [](R& o, const json& v, const std::string& k) { o.foot_lock = boolean(v, k); },
        [](const R& o) { return json(o.foot_lock); });
    add(
        "carry_root", "on|off",
        "with the foot lock, move the root as far as the planted feet take it, so a walk played "
        "slower than it was taken does not glide over its feet; off: the root as blended "
        "(default on)",
        [](R& o, const json& v, const std::string& k) { o.carry_root = boolean(v, k); },
        [](const R& o) { return json(o.carry_root); });
    add(
        "plant_glides", "on|off",
        "with the foot lock, a foot that stays on the floor while the root travels and the foot "
        "does not move under the body counts as planted, so a blend frozen in mid-step stands "
        "instead of sliding; off for an original that slides on purpose (default on)",
        [](R& o, const json& v, const std::string& k) { o.plant_glides = boolean(v, k); },
        [](const R& o) { return json(o.plant_glides); });
    add(
        "speed_limit", "X",
        "no output frame moves its joints faster than X times the original's fastest frame "
        "does: where the blend sweeps through poses faster, the pose falls behind it and catches "
        "up; 0 to 10, 0 = off (default " +
            num(defaults.speed_limit) + ")",
        [](R& o, const json& v, const std::string& k) {
          o.speed_limit = number_in(v, k, 0.0, 10.0);
        },
        [](const R& o) { return json(o.speed_limit); });
    return table_;
  }();
  return table;
}

}  // namespace

OptionError::OptionError(std::string key, std::string detail)
    : std::invalid_argument(key + ": " + detail),
      key_(std::move(key)),
      detail_(std::move(detail)) {}

const std::vector<OptionInfo>& option_table() {
  static const std::vector<OptionInfo> infos = [] {
    std::vector<OptionInfo> v;
    for (const Entry& e : entries()) v.push_back(e.info);
    return v;
  }();
  return infos;
}

void set_option(RunOptions& options, std::string_view key, const json& value) {
  for (const Entry& e : entries()) {
    if (e.info.key == key) {
      e.set(options, value, e.info.key);
      return;
    }
  }
  std::string known;
  for (const Entry& e : entries()) known += (known.empty() ? "" : ", ") + e.info.key;
  throw OptionError(std::string(key), "unknown option (expected one of " + known + ")");
}

json options_json(const RunOptions& options, bool resolved) {
  json j = json::object();
  for (const Entry& e : entries()) j[e.info.key] = e.get(options);
  if (!resolved) {
    j["precision"] = align::to_string(options.align.precision);
    j["threads"] = options.align.threads;
  }
  return j;
}

control::LoadOptions RunOptions::load_options() const {
  control::LoadOptions lo;
  lo.fps = control_fps.value_or(fps);
  lo.sketch_fps = fps;
  lo.sketch_sigma = sigma;
  lo.audio_fps = fps;
  lo.audio_standardize = standardize;
  if (control_range) {
    lo.start = control_range->start;
    lo.end = control_range->end;
  }
  return lo;
}

std::string RunOptions::validate() const {
  std::string m = align.validate();
  auto bad = [&](const std::string& text) { m += (m.empty() ? "" : "; ") + text; };
  if (!(fps >= 1.0 && fps <= 1000.0)) bad("fps must be from 1 to 1000 (got " + num(fps) + ")");
  if (trim < -1) bad("trim must be -1 (auto) or a frame count (got " + std::to_string(trim) + ")");
  if (control_fps && !(*control_fps >= 0.001 && *control_fps <= 10000.0)) {
    bad("control_fps must be from 0.001 to 10000 (got " + num(*control_fps) + ")");
  }
  if (!(speed_limit >= 0.0 && speed_limit <= 10.0))
    bad("speed_limit must be from 0 to 10 (got " + num(speed_limit) + ")");
  if (!(sigma >= 0.0 && sigma <= 1000.0))
    bad("sigma must be from 0 to 1000 (got " + num(sigma) + ")");
  if (seconds && !(*seconds >= 0.1 && *seconds <= 36000.0))
    bad("seconds must be from 0.1 to 36000 (got " + num(*seconds) + ")");
  for (const auto* r : {&range, &control_range}) {
    if (*r && !((*r)->start >= 0 && (*r)->end > (*r)->start && std::isfinite((*r)->end))) {
      bad(std::string(r == &range ? "range" : "control_range") +
          " must be S0:S1 with 0 <= S0 < S1");
    }
  }
  return m;
}

std::optional<SecondsRange> parse_seconds_range(std::string_view text) {
  const std::string s(text);
  const size_t colon = s.find(':');
  if (colon == std::string::npos) return std::nullopt;
  const std::optional<double> a = as_number(json(s.substr(0, colon)));
  const std::optional<double> b = as_number(json(s.substr(colon + 1)));
  if (!a || !b || !(*a >= 0) || !(*b > *a) || !std::isfinite(*b)) return std::nullopt;
  return SecondsRange{*a, *b};
}

std::string to_string(const SecondsRange& r) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.12g:%.12g", r.start, r.end);
  return buf;
}

}  // namespace mamm::pipeline
