// mamm align: motion + control -> a new motion that follows the control.
#include <nlohmann/json.hpp>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "control_args.hpp"
#include "memory_estimate.hpp"
#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/control/keyframes.hpp"
#include "mamm/control/load.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/motion/features.hpp"
#include "mamm/motion/resample.hpp"
#include "mamm/motion/trim.hpp"
#include "mamm/patch/patches.hpp"
#include "mamm/report/heatmap.hpp"

namespace mamm::cli {
namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// "4096" for whole MB, "0.5" otherwise.
std::string mb_text(double mb) {
  char buf[64];
  std::snprintf(buf, sizeof buf, mb == std::floor(mb) ? "%.0f" : "%.1f", mb);
  return buf;
}

const align::AlignOptions kDefaults;

const std::string kAlignUsage =
    "usage: mamm align --motion M.bvh --control FILE --out OUT.bvh [options]\n";

std::vector<FlagSpec> align_flags() {
  return {
      {"--motion", "M.bvh", "the original motion (any BVH skeleton)"},
      {"--control", "FILE", "the control: waveform (.csv, .json), labels (.txt), motion (.bvh), matrix (.csv), sketch (.json, .svg, .csv), audio (.wav, .flac, .ogg)"},
      {"--control-type", "T", "wave, labels, motion, matrix, sketch or audio (default: from the extension)"},
      {"--control-fps", "F", "rate of a control stored as plain CSV, labels or untimed sketch points (default: the working rate)"},
      {"--sigma", "S", "sketches: Gaussian smoothing in frames (default 2)"},
      {"--control-range", "S0:S1", "use only seconds S0 to S1 of the control (audio: only they are decoded; default: all of it)"},
      {"--standardize", "", "audio: standardise each MFCC coefficient (zero mean, unit variance)"},
      {"--out", "OUT.bvh", "the output motion (written atomically)"},
      {"--report", "R.json", "write a JSON report: options used, per-stage losses and seconds, quality"},
      {"--plots", "DIR", "write PNG heat maps of D_Y, D_X' and the plan into DIR"},
      {"--keyframes", "K.json", "soft, hard and negative keyframes (format in the README)"},
      {"--alpha", "A", "GW weight vs. fidelity, 0..1 (default " + num(kDefaults.alpha) + ")"},
      {"--lambda", "L", "weight of the soft column marginal, >= 0, 'inf' for balanced (default " + num(kDefaults.lambda) + ")"},
      {"--epsilon", "E", "entropy weight, > 0 (default " + num(kDefaults.epsilon) + ")"},
      {"--stages", "N", "coarse-to-fine stages, 1..12 (default " + std::to_string(kDefaults.stages) + ")"},
      {"--rounds", "M", "extract-solve-blend rounds per stage (default " + std::to_string(kDefaults.rounds) + ")"},
      {"--patch", "P", "frames per patch, odd (default " + std::to_string(kDefaults.patch) + ")"},
      {"--normalize", "max|mean", std::string("patch-distance normalisation (default ") + align::to_string(kDefaults.normalize) + ")"},
      {"--iterations", "K", "mirror-descent iterations per solve (default " + std::to_string(kDefaults.solver_iterations) + ")"},
      {"--loop", "", "make the output an infinite loop (circular patches, seamless root motion)"},
      {"--schedule", "fast|exact", std::string("fast (low-rank GW, plan reuse; the default) or the paper's exact schedule (default ") +
                                       align::to_string(kDefaults.schedule) + ")"},
      {"--precision", "P", std::string("auto, single or double: the solver's floating point: auto is single with the fast schedule, double with the exact one (default ") +
                                                align::to_string(kDefaults.precision) + ")"},
      {"--threads", "N", "alignment threads (solver, W cost, blend, set-up), 1 to 64, or 0 for one per core (here " + std::to_string(kDefaults.thread_count()) +
                             "); the output is bit-identical for any count (default 0)"},
      {"--seconds", "S", "stretch the control to S seconds (default: its own length)"},
      {"--fps", "F", "working rate: the motion, the control and the output (default 30)"},
      {"--range", "S0:S1", "use only seconds S0 to S1 of the original motion (default: all of it)"},
      {"--trim", "auto|none|N", "drop leading outlier frames of the motion (T-pose): auto, none or a count (default auto)"},
      {"--max-memory", "SIZE", "refuse a run whose estimated peak memory is larger: MB, or with a unit (512M, 2G) (default: half of the physical memory, here " +
                                   mb_text(default_max_memory_mb()) + " MB)"},
  };
}

// SIGINT and SIGTERM while aligning: the handler only records the signal; the progress callback
// then cancels align::align, and run_align reports it and writes nothing.
volatile std::sig_atomic_t g_signal = 0;

extern "C" void record_signal(int sig) { g_signal = sig; }

// Installs record_signal for SIGINT and SIGTERM for its lifetime (SA_RESETHAND: a second signal
// of the same kind kills at once, as without the handler). A signal the caller ignores (SIG_IGN,
// e.g. SIGINT for a background job of a script) stays ignored.
class SignalsAsCancellation {
 public:
  SignalsAsCancellation() {
    g_signal = 0;
    for (int i = 0; i < 2; ++i) {
      struct sigaction sa = {};
      sa.sa_handler = record_signal;
      sigemptyset(&sa.sa_mask);
      sa.sa_flags = SA_RESETHAND;
      installed_[i] = ::sigaction(kSignals[i], nullptr, &old_[i]) == 0 && old_[i].sa_handler != SIG_IGN &&
                      ::sigaction(kSignals[i], &sa, nullptr) == 0;
    }
  }
  ~SignalsAsCancellation() {
    for (int i = 0; i < 2; ++i) {
      if (installed_[i]) ::sigaction(kSignals[i], &old_[i], nullptr);
    }
  }
  SignalsAsCancellation(const SignalsAsCancellation&) = delete;
  SignalsAsCancellation& operator=(const SignalsAsCancellation&) = delete;

  static int received() { return g_signal; }

 private:
  static constexpr int kSignals[2] = {SIGINT, SIGTERM};
  struct sigaction old_[2] = {};
  bool installed_[2] = {false, false};
};

const char* signal_name(int sig) { return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal"; }

// A progress bar on a terminal, plain lines otherwise.
class ProgressPrinter {
 public:
  ProgressPrinter() : tty_(::isatty(2) == 1) {}
  bool operator()(const align::Progress& p) {
    if (tty_) {
      const int width = 30;
      const int filled = static_cast<int>(p.fraction * width + 0.5);
      std::fprintf(stderr, "\r[%s%s] stage %d/%d round %2d/%d %3.0f%%", std::string(filled, '#').c_str(),
                   std::string(width - filled, ' ').c_str(), p.stage + 1, p.stages, std::max(p.round + 1, 0), p.rounds,
                   100.0 * p.fraction);
      if (p.fraction >= 1.0) std::fprintf(stderr, "\n");
    } else if (p.round == p.rounds - 1) {
      std::fprintf(stderr, "stage %d/%d done (%3.0f%%)\n", p.stage + 1, p.stages, 100.0 * p.fraction);
    }
    return true;
  }

 private:
  bool tty_;
};

nlohmann::json terms_json(const ot::FsugwTerms& t) {
  return {{"gw", t.gw}, {"w", t.w}, {"kl", t.kl}, {"entropy", t.entropy}, {"objective", t.objective}};
}

}  // namespace

int run_align(const std::vector<std::string>& words) {
  const std::vector<FlagSpec> flags = align_flags();
  const std::string usage = kAlignUsage + "(mamm align --help lists the options)\n";
  return guarded("align", usage, [&] {
    const Args args(words, flags);
    if (args.help()) {
      std::printf("%s\nRe-times and re-composes the motion so that it follows the control (Metric-Aligning\n"
                  "Motion Matching): the output has the control's length at the working rate, and each of\n"
                  "its patches is a blend of the original's patches.\n\noptions:\n%s\n"
                  "exit codes: 0 success, 1 bad input (or over --max-memory), 2 bad usage; SIGINT (Ctrl-C) or\n"
                  "SIGTERM: the run stops after the solve in progress, writes nothing and ends by that signal\n"
                  "(a shell shows 130 or 143)\n",
                  kAlignUsage.c_str(), format_flags(flags).c_str());
      return kExitOk;
    }
    if (!args.positional().empty()) throw UsageError("unexpected argument '" + args.positional()[0] + "'");
    for (const char* required : {"--motion", "--control", "--out"}) {
      if (!args.has(required)) throw UsageError(std::string("missing ") + required);
    }
    const std::string motion_path = *args.get("--motion");
    const std::string control_path = *args.get("--control");
    const std::string out_path = *args.get("--out");
    namespace fs = std::filesystem;
    auto same_file = [](const std::string& a, const std::string& b) {
      std::error_code ec;
      return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
    };
    if (same_file(out_path, motion_path) || same_file(out_path, control_path)) {
      throw UsageError("--out " + out_path + " would overwrite an input");
    }
    if (args.has("--report")) {
      const std::string rp = *args.get("--report");
      if (same_file(rp, out_path)) throw UsageError("--report and --out name the same file");
      if (same_file(rp, motion_path) || same_file(rp, control_path)) throw UsageError("--report " + rp + " would overwrite an input");
    }

    align::AlignOptions opt;
    if (auto v = args.number("--alpha", 0.0, 1.0)) opt.alpha = *v;
    if (auto s = args.get("--lambda"); s && (*s == "inf" || *s == "infinity")) {
      opt.lambda = std::numeric_limits<double>::infinity();
    } else if (auto v = args.number("--lambda", 0.0, 1e6)) {
      opt.lambda = *v;
    }
    if (auto v = args.number("--epsilon", 1e-6, 1e6)) {
      opt.epsilon = *v;
    }
    if (auto v = args.number("--stages", 1, 12)) opt.stages = static_cast<int>(*v);
    if (auto v = args.number("--rounds", 1, 1000)) opt.rounds = static_cast<int>(*v);
    if (auto v = args.number("--patch", 3, 61)) opt.patch = static_cast<int>(*v);
    if (auto v = args.number("--iterations", 1, 10000)) opt.solver_iterations = static_cast<int>(*v);
    for (const char* f : {"--stages", "--rounds", "--patch", "--iterations"}) {
      if (auto v = args.number(f, -1e9, 1e9); v && *v != std::floor(*v)) throw UsageError(std::string("option '") + f + "' expects a whole number");
    }
    if (auto s = args.get("--normalize")) {
      if (*s == "max") {
        opt.normalize = align::Normalization::Max;
      } else if (*s == "mean") {
        opt.normalize = align::Normalization::Mean;
      } else {
        throw UsageError("option '--normalize' expects max or mean, got '" + *s + "'");
      }
    }
    opt.loop = args.has("--loop");
    if (auto sc = args.get("--schedule")) {
      if (*sc == "fast") {
        opt.schedule = align::Schedule::Fast;
      } else if (*sc == "exact") {
        opt.schedule = align::Schedule::Exact;
      } else {
        throw UsageError("option '--schedule' expects fast or exact, got '" + *sc + "'");
      }
    }
    if (auto pr = args.get("--precision")) {
      if (*pr == "auto") {
        opt.precision = align::Precision::Auto;
      } else if (*pr == "single") {
        opt.precision = align::Precision::Single;
      } else if (*pr == "double") {
        opt.precision = align::Precision::Double;
      } else {
        throw UsageError("option '--precision' expects auto, single or double, got '" + *pr + "'");
      }
    }
    if (auto v = args.number("--threads", 0, 64)) {
      if (*v != std::floor(*v)) throw UsageError("option '--threads' expects a whole number");
      opt.threads = static_cast<int>(*v);
    }
    if (const std::string m = opt.validate(); !m.empty()) throw UsageError(m);
    const double fps = args.number("--fps", 1.0, 1000.0).value_or(30.0);
    const std::optional<double> seconds = args.number("--seconds", 0.1, 36000.0);
    const std::optional<double> control_fps = args.number("--control-fps", 0.001, 10000.0);
    const control::Kind kind = control_kind(args, control_path);
    if (control_fps && kind == control::Kind::Motion) {
      throw UsageError("--control-fps does not apply to a motion control (a BVH states its own rate)");
    }
    const std::string trim = args.get("--trim").value_or("auto");
    int trim_count = -1;  // -1: auto
    if (trim == "none") {
      trim_count = 0;
    } else if (trim != "auto") {
      char* end = nullptr;
      errno = 0;
      const long n = std::strtol(trim.c_str(), &end, 10);
      if (trim.empty() || *end != '\0' || n < 0 || n > 1000000 || errno != 0) {
        throw UsageError("option '--trim' expects auto, none or a frame count from 0 to 1000000, got '" + trim + "'");
      }
      trim_count = static_cast<int>(n);
    }
    double max_memory_mb = default_max_memory_mb();
    if (auto s = args.get("--max-memory")) {
      const std::optional<double> v = parse_megabytes(*s);
      if (!v) throw UsageError("option '--max-memory' expects a size in MB (512) or with a unit (512M, 2G), got '" + *s + "'");
      if (!(*v > 0)) throw UsageError("option '--max-memory' must be more than 0 MB, got '" + *s + "'");
      max_memory_mb = *v;
    }

    // From here on SIGINT and SIGTERM cancel the run instead of killing it.
    const SignalsAsCancellation signals;
    auto interrupted = [&](const char* what) {
      if (::isatty(2) == 1) std::fprintf(stderr, "\n");  // after a progress bar
      const int sig = signals.received();
      std::fprintf(stderr, "mamm align: interrupted (%s)%s\n", signal_name(sig), what);
      std::fflush(stderr);
      // End by the signal itself (its default action), so a parent sees death by SIGINT or
      // SIGTERM: a shell shows $? 130 / 143 and a shell loop stops ("wait and cooperative exit").
      // Nothing is left to clean up here: no output is open. 128 + the signal if it survives.
      ::signal(sig, SIG_DFL);
      ::raise(sig);
      return 128 + sig;
    };

    // The original, at the working rate, without a leading T-pose.
    const motion::Motion original = io::read_bvh(motion_path);
    motion::Motion m = motion::resample(original, fps);
    int trimmed = trim_count < 0 ? motion::leading_outliers(m) : trim_count;
    if (trimmed >= m.frames() - opt.patch) {
      throw io::IoError(motion_path, 0, "too short: " + std::to_string(m.frames()) + " frames at " + num(fps) +
                                            " fps after trimming " + std::to_string(trimmed) + ", need at least " +
                                            std::to_string(opt.patch + 1));
    }
    m = motion::drop_leading(m, trimmed);
    if (auto range = args.get("--range")) {
      double s0 = 0, s1 = 0;
      char colon = 0;
      std::istringstream in(*range);
      if (!(in >> s0 >> colon >> s1) || colon != ':' || !in.eof() || !(s0 >= 0) || !(s1 > s0)) {
        throw UsageError("option '--range' expects S0:S1 in seconds with 0 <= S0 < S1, got '" + *range + "'");
      }
      const int f0 = std::max(0, static_cast<int>(std::lround(s0 * fps)) - trimmed);
      const int f1 = std::min(static_cast<int>(std::lround(s1 * fps)) - trimmed, m.frames() - 1);
      if (f1 - f0 + 1 < opt.patch) {
        throw io::IoError(motion_path, 0, "--range " + *range + " leaves fewer frames than one patch of " + std::to_string(opt.patch));
      }
      m = motion::drop_leading(m, f0);
      m.translations.conservativeResize(f1 - f0 + 1, Eigen::NoChange);
      m.rotations.resize(static_cast<size_t>(f1 - f0 + 1) * m.joints());
      trimmed += f0;
    }
    const motion::FeatureLayout layout = motion::feature_layout(m);
    const Eigen::MatrixXd X = motion::encode(m, layout);

    const control::LoadOptions lo = control_load_options(args, fps);
    control::Sequence y = control::load_for_alignment(control_path, kind, lo, fps, seconds);
    if (control_fps && y.source_fps != *control_fps && kind != control::Kind::Sketch) {
      throw UsageError("--control-fps " + num(*control_fps) + " conflicts with the rate " + num(y.source_fps) + " that " +
                       control_path + " states");
    }
    if (y.frames() < opt.patch) {
      throw io::IoError(control_path, 0, "too short: " + std::to_string(y.frames()) + " frames at " + num(fps) +
                                             " fps, need at least one patch of " + std::to_string(opt.patch));
    }

    align::Constraints cons;
    if (auto k = args.get("--keyframes")) {
      cons = control::load_keyframes(*k, {fps, original.fps, trimmed});
      // Soft keyframes given as raw control values (a canvas point) get the control's own
      // normalisation (sketches are centred and scaled).
      for (align::SoftKeyframe& s : cons.soft) {
        if (s.control_frame < 0 && y.offset.size() == s.control_value.size()) {
          s.control_value = ((s.control_value.transpose() - y.offset) * y.scale).transpose();
        }
      }
      if (const std::string msg = cons.validate(static_cast<int>(X.rows()), y.frames(), y.dims()); !msg.empty()) {
        throw io::IoError(*k, 0, msg);
      }
    }

    std::fprintf(stderr, "mamm align: %d original frames x %d control frames (%d dims) at %s fps\n",
                 static_cast<int>(X.rows()), y.frames(), y.dims(), num(fps).c_str());
    const MemoryEstimate memory = estimate_peak_memory({static_cast<int>(X.rows()), y.frames(), opt.patch,
                                                        static_cast<int>(cons.soft.size()), opt.loop,
                                                        opt.schedule == align::Schedule::Exact});
    const double need_mb = std::ceil(memory.peak_bytes / kBytesPerMB);
    if (memory.peak_bytes / kBytesPerMB > max_memory_mb) {
      std::fprintf(stderr,
                   "mamm align: the alignment needs about %.0f MB, more than --max-memory %s MB; use fewer frames "
                   "(--range, --fps) or raise --max-memory\n",
                   need_mb, mb_text(max_memory_mb).c_str());
      return kExitBadInput;
    }
    std::fprintf(stderr, "mamm align: estimated peak memory %.0f MB (--max-memory %s MB)\n", need_mb,
                 mb_text(max_memory_mb).c_str());
    if (signals.received()) return interrupted("; nothing written");
    ProgressPrinter printer;
    const align::AlignResult r = align::align(X, y.values, opt, cons, [&](const align::Progress& p) {
      return printer(p) && !signals.received();
    });
    if (r.status == align::AlignStatus::Cancelled && signals.received()) return interrupted("; nothing written");
    if (!r.ok()) throw io::IoError(control_path, 0, std::string("alignment failed: ") + r.message);

    motion::Motion out = motion::decode(r.output, layout, m);
    const align::Quality q = align::quality(X, r.output, y.values, opt.patch, opt.loop);
    // Past this point the outputs are written in full (BVH, plots, report), even if a signal comes.
    if (signals.received()) return interrupted("; nothing written");
    io::write_bvh(out_path, out);

    if (auto dir = args.get("--plots")) {
      std::error_code ec;
      fs::create_directories(*dir, ec);
      if (ec) throw io::IoError(*dir, 0, "cannot create the plots folder: " + ec.message());
      const patch::PatchSpec sy{opt.patch, opt.loop};
      report::write_heatmap((fs::path(*dir) / "D_Y.png").string(), patch::self_distances(y.values, sy));
      report::write_heatmap((fs::path(*dir) / "D_Xout.png").string(), patch::self_distances(r.output, sy));
      report::write_heatmap((fs::path(*dir) / "plan.png").string(), r.plan);
    }
    if (auto rp = args.get("--report")) {
      nlohmann::json j;
      j["mamm_version"] = MAMM_VERSION;
      j["status"] = align::to_string(r.status);
      j["inputs"] = {{"motion", motion_path}, {"motion_frames", original.frames()}, {"motion_fps", original.fps},
                     {"leading_frames_dropped", trimmed}, {"frames_used", X.rows()}, {"control", control_path}, {"control_type", y.kind},
                     {"control_frames", y.frames()}, {"control_dims", y.dims()}, {"labels", y.labels}};
      j["options"] = {{"alpha", opt.alpha}, {"lambda", std::isinf(opt.lambda) ? nlohmann::json("inf") : nlohmann::json(opt.lambda)},
                      {"epsilon", opt.epsilon}, {"stages", opt.stages}, {"rounds", opt.rounds}, {"patch", opt.patch},
                      {"normalize", align::to_string(opt.normalize)}, {"solver_iterations", opt.solver_iterations},
                      {"loop", opt.loop}, {"schedule", align::to_string(opt.schedule)},
                      {"precision", opt.single_precision() ? "single" : "double"}, {"threads", opt.thread_count()}, {"rank_x", opt.rank_x},
                      {"rank_y", opt.rank_y}, {"pca_dims", opt.pca_dims}, {"fps", fps}, {"seconds", seconds ? nlohmann::json(*seconds) : nlohmann::json(nullptr)},
                      {"control_fps", control_fps ? nlohmann::json(*control_fps) : nlohmann::json(nullptr)}, {"trim", trim},
                      {"range", args.get("--range") ? nlohmann::json(*args.get("--range")) : nlohmann::json(nullptr)},
                      {"control_range", args.get("--control-range") ? nlohmann::json(*args.get("--control-range")) : nlohmann::json(nullptr)}};
      j["keyframes"] = {{"soft", cons.soft.size()}, {"hard", cons.hard.size()}, {"negative", cons.negative.size()}};
      nlohmann::json stages = nlohmann::json::array();
      for (const align::StageReport& s : r.stages) {
        stages.push_back({{"frames_x", s.frames_x}, {"frames_y", s.frames_y}, {"patches_x", s.patches_x},
                          {"patches_y", s.patches_y}, {"seconds", s.seconds}, {"solves", s.solves},
                          {"gw_evaluations", s.gw_evaluations}, {"losses", terms_json(s.terms)}});
      }
      j["stages"] = stages;
      j["seconds"] = r.seconds;
      j["gw_evaluations"] = r.gw_evaluations;
      j["quality"] = {{"structure", q.structure}, {"spread", q.spread}, {"fidelity", q.fidelity},
                      {"static", q.static_frames}, {"jitter", q.jitter}};
      j["output"] = {{"path", out_path}, {"frames", out.frames()}, {"fps", out.fps}};
      io::write_file_atomically(*rp, j.dump(2) + "\n");
    }
    std::printf("wrote %s: %d frames at %s fps (%.2f s of alignment; structure %.3f, fidelity %.3f, static %.3f)\n",
                out_path.c_str(), out.frames(), num(fps).c_str(), r.seconds, q.structure, q.fidelity, q.static_frames);
    if (signals.received()) return interrupted(" while writing; the outputs were written in full");
    return kExitOk;
  });
}

}  // namespace mamm::cli
