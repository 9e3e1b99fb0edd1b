// mamm align: motion + control -> a new motion that follows the control.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/control/keyframes.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_motion.hpp"
#include "mamm/patch/patches.hpp"
#include "mamm/pipeline/format_number.hpp"
#include "mamm/pipeline/library_cache.hpp"
#include "mamm/pipeline/library_schedule.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/report.hpp"
#include "mamm/pipeline/run_alignment.hpp"
#include "mamm/pipeline/run_options.hpp"
#include "mamm/report/heatmap.hpp"
#include "memory_estimate.hpp"
#include "option_flags.hpp"

namespace mamm::cli {
namespace {

std::string num(double v) { return pipeline::format_number(v); }

// "4096" for whole MB, "0.5" otherwise.
std::string mb_text(double mb) {
  char buf[64];
  std::snprintf(buf, sizeof buf, mb == std::floor(mb) ? "%.0f" : "%.1f", mb);
  return buf;
}

const std::string kAlignUsage =
    "usage: mamm align --motion M.bvh --control FILE --out OUT.bvh [options]\n";

std::vector<FlagSpec> align_flags() {
  std::vector<FlagSpec> f = {
      {"--motion", "M.bvh",
       "the original motion (any BVH skeleton); repeat it, or name a folder (its .bvh files in "
       "name order), for a library of clips on one skeleton",
       true},
      {"--control", "FILE",
       "the control: waveform (.csv, .json), labels (.txt), motion (.bvh), matrix (.csv), sketch "
       "(.json, .svg, .csv), audio (.wav, .flac, .ogg)"},
      {"--out", "OUT.bvh",
       "the output motion (written atomically): BVH, or glTF 2.0 for .glb / .gltf"},
      {"--gltf-scale", "M",
       "metres per file unit in a .glb / .gltf output (default: picked from the skeleton's size, "
       "docs/gltf.md)"},
      {"--report", "R.json",
       "write a JSON report: options used, per-stage losses and seconds, quality"},
      {"--plots", "DIR", "write PNG heat maps of D_Y, D_X' and the plan into DIR"},
      {"--keyframes", "K.json", "soft, hard and negative keyframes (format in the README)"},
      {"--cache", "auto|off|FILE",
       "the library's prepared features, reused while its files and the options that shape them "
       "are the same: auto caches a --motion FOLDER in FOLDER/.mamm-cache/, FILE caches any "
       "original there (default: auto; docs/libraries.md)"},
  };
  // Every alignment option, from the library's one table (pipeline::option_table).
  for (FlagSpec& o : option_flags()) f.push_back(std::move(o));
  f.push_back({"--max-memory", "SIZE",
               "refuse a run whose estimated peak memory is larger: MB, or with a unit (512M, 2G) "
               "(default: half of the physical memory, here " +
                   mb_text(default_max_memory_mb()) + " MB)"});
  return f;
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
      installed_[i] = ::sigaction(kSignals[i], nullptr, &old_[i]) == 0 &&
                      old_[i].sa_handler != SIG_IGN && ::sigaction(kSignals[i], &sa, nullptr) == 0;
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

const char* signal_name(int sig) {
  return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
}

// A progress bar on a terminal, plain lines otherwise.
class ProgressPrinter {
 public:
  ProgressPrinter() : tty_(::isatty(2) == 1) {}
  bool operator()(const align::Progress& p) {
    if (tty_) {
      const int width = 30;
      const int filled = static_cast<int>(p.fraction * width + 0.5);
      std::fprintf(stderr, "\r[%s%s] stage %d/%d round %2d/%d %3.0f%%",
                   std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(),
                   p.stage + 1, p.stages, std::max(p.round + 1, 0), p.rounds, 100.0 * p.fraction);
      if (p.fraction >= 1.0) std::fprintf(stderr, "\n");
    } else if (p.round == p.rounds - 1) {
      std::fprintf(stderr, "stage %d/%d done (%3.0f%%)\n", p.stage + 1, p.stages,
                   100.0 * p.fraction);
    }
    return true;
  }

 private:
  bool tty_;
};

}  // namespace

int run_align(const std::vector<std::string>& words) {
  const std::vector<FlagSpec> flags = align_flags();
  const std::string usage = kAlignUsage + "(mamm align --help lists the options)\n";
  return guarded("align", usage, [&] {
    const Args args(words, flags);
    if (args.help()) {
      std::printf(
          "%s\nRe-times and re-composes the motion so that it follows the control "
          "(Metric-Aligning\n"
          "Motion Matching): the output has the control's length at the working rate, and each of\n"
          "its patches is a blend of the original's patches.\n\noptions:\n%s\n"
          "exit codes: 0 success, 1 bad input (or over --max-memory), 2 bad usage; SIGINT (Ctrl-C) "
          "or\n"
          "SIGTERM: the run stops after the solve in progress, writes nothing and ends by that "
          "signal\n"
          "(a shell shows 130 or 143)\n",
          kAlignUsage.c_str(), format_flags(flags).c_str());
      return kExitOk;
    }
    if (!args.positional().empty())
      throw UsageError("unexpected argument '" + args.positional()[0] + "'");
    for (const char* required : {"--motion", "--control", "--out"}) {
      if (!args.has(required)) throw UsageError(std::string("missing ") + required);
    }
    // A library: every --motion in order, a folder as its .bvh files sorted by name.
    const std::vector<std::string> motion_paths =
        pipeline::expand_motion_paths(args.all("--motion"));
    const std::string control_path = *args.get("--control");
    const std::string out_path = *args.get("--out");
    const std::optional<double> gltf_scale = args.number("--gltf-scale", 1e-9, 1e9);
    if (gltf_scale && !io::gltf_container_for(out_path))
      throw UsageError("--gltf-scale applies to a .glb or .gltf --out only");
    namespace fs = std::filesystem;
    auto same_file = [](const std::string& a, const std::string& b) {
      std::error_code ec;
      return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
    };
    auto is_input = [&](const std::string& p) {
      return same_file(p, control_path) ||
             std::any_of(motion_paths.begin(), motion_paths.end(),
                         [&](const std::string& m) { return same_file(p, m); });
    };
    if (is_input(out_path)) throw UsageError("--out " + out_path + " would overwrite an input");
    const std::string cache_path =
        pipeline::library_cache_path({args.get("--cache").value_or("auto")}, args.all("--motion"));
    if (!cache_path.empty()) {
      if (same_file(cache_path, out_path)) throw UsageError("--cache and --out name the same file");
      if (is_input(cache_path))
        throw UsageError("--cache " + cache_path + " would overwrite an input");
      if (args.has("--report") && same_file(cache_path, *args.get("--report")))
        throw UsageError("--cache and --report name the same file");
    }
    if (args.has("--report")) {
      const std::string rp = *args.get("--report");
      if (same_file(rp, out_path)) throw UsageError("--report and --out name the same file");
      if (is_input(rp)) throw UsageError("--report " + rp + " would overwrite an input");
    }

    const pipeline::RunOptions opt = options_from_flags(args);
    const align::AlignOptions& aopt = opt.align;
    const double fps = opt.fps;
    double max_memory_mb = default_max_memory_mb();
    if (auto s = args.get("--max-memory")) {
      const std::optional<double> v = parse_megabytes(*s);
      if (!v)
        throw UsageError(
            "option '--max-memory' expects a size in MB (512) or with a unit (512M, 2G), got '" +
            *s + "'");
      if (!(*v > 0))
        throw UsageError("option '--max-memory' must be more than 0 MB, got '" + *s + "'");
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

    // The original and the control as every front end prepares them (pipeline::prepare_*), side
    // by side: the original on a second thread while this one decodes the control (audio is the
    // longest part). Errors are reported as before, the original's first.
    // A library is read file by file, or from its cache (pipeline::read_library).
    std::vector<std::string> original_warnings;  // the BVH reader's and the cache's
    std::future<pipeline::LibraryRead> original_job = std::async(std::launch::async, [&] {
      return pipeline::read_library(motion_paths, opt, cache_path, &original_warnings);
    });
    std::optional<pipeline::PreparedControl> control_or;
    std::exception_ptr control_error;
    try {
      control_or = pipeline::prepare_control(control_path, opt);
    } catch (...) {
      control_error = std::current_exception();
    }
    pipeline::LibraryRead read = original_job.get();  // its error comes first
    for (const std::string& w : original_warnings)
      std::fprintf(stderr, "mamm align: warning: %s\n", w.c_str());
    if (!read.cache_note.empty()) std::fprintf(stderr, "mamm align: %s\n", read.cache_note.c_str());
    const pipeline::PreparedOriginal original = std::move(read.original);
    if (control_error) std::rethrow_exception(control_error);
    const pipeline::PreparedControl control = std::move(*control_or);
    for (const std::string& w : control.y.warnings)
      std::fprintf(stderr, "mamm align: warning: %s\n", w.c_str());
    const Eigen::MatrixXd& X = original.X;
    const control::Sequence& y = control.y;

    align::Constraints cons;
    if (auto k = args.get("--keyframes")) {
      cons = control::load_keyframes(*k, control.keyframe_timing(original, fps));
      if (const std::string msg = pipeline::check_constraints(cons, original, control, aopt.patch);
          !msg.empty()) {
        throw io::IoError(*k, 0, msg);
      }
    }

    std::fprintf(stderr, "mamm align: %d original frames x %d control frames (%d dims) at %s fps\n",
                 static_cast<int>(X.rows()), y.frames(), y.dims(), num(fps).c_str());
    if (original.library()) {
      std::fprintf(stderr, "mamm align: a library of %d clips on one skeleton\n",
                   static_cast<int>(original.clips.size()));
    }
    AlignSize size{
        static_cast<int>(X.rows()),         y.frames(), aopt.patch,
        static_cast<int>(cons.soft.size()), aopt.loop,  aopt.schedule == align::Schedule::Exact};
    size.library =
        pipeline::effective_schedule(opt, static_cast<int>(X.rows())) == align::Schedule::Library;
    size.library_budget = aopt.library_budget;
    size.channels = static_cast<int>(X.cols());
    size.joints = original.motion.joints();
    size.pca_dims = aopt.pca_dims;
    if (size.library && aopt.schedule == align::Schedule::Fast) {
      std::fprintf(stderr,
                   "mamm align: %d original frames: above %d the fast schedule switches to the "
                   "library schedule (%d frames kept; --schedule exact stays dense)\n",
                   static_cast<int>(X.rows()), pipeline::kLibraryAutoFrames, aopt.library_budget);
    }
    const MemoryEstimate memory = estimate_peak_memory(size);
    const double need_mb = std::ceil(memory.peak_bytes / kBytesPerMB);
    if (memory.peak_bytes / kBytesPerMB > max_memory_mb) {
      std::fprintf(stderr,
                   "mamm align: the alignment needs about %.0f MB, more than --max-memory %s MB; "
                   "use fewer frames "
                   "(--range, --fps) or raise --max-memory\n",
                   need_mb, mb_text(max_memory_mb).c_str());
      return kExitBadInput;
    }
    std::fprintf(stderr, "mamm align: estimated peak memory %.0f MB (--max-memory %s MB)\n",
                 need_mb, mb_text(max_memory_mb).c_str());
    if (signals.received()) return interrupted("; nothing written");
    ProgressPrinter printer;
    const pipeline::Outcome outcome = pipeline::run_alignment(
        original, control, opt, cons,
        [&](const align::Progress& p) { return printer(p) && !signals.received(); });
    const align::AlignResult& r = outcome.result;
    if (outcome.library.used)
      std::fprintf(stderr, "mamm align: %s\n", outcome.library.note.c_str());
    if (r.status == align::AlignStatus::Cancelled && signals.received())
      return interrupted("; nothing written");
    if (!r.ok()) {
      std::fprintf(stderr, "mamm align: the alignment failed (%s): %s\n",
                   align::to_string(r.status), r.message.c_str());
      return kExitBadInput;
    }
    const motion::Motion& out = outcome.output;
    const align::Quality& q = outcome.quality;
    if (original.library()) {
      // Each clip's share of the output (the report's provenance.share lists every clip): the
      // largest first, at most kListed of them, so a library of hundreds of takes gives one
      // readable line; then what the rest supplied and how many supplied nothing.
      constexpr size_t kListed = 8;
      const std::vector<double>& share = outcome.provenance.share;
      std::vector<size_t> order(original.clips.size());
      std::iota(order.begin(), order.end(), size_t{0});
      std::stable_sort(order.begin(), order.end(),
                       [&](size_t a, size_t b) { return share[a] > share[b]; });
      const auto rounded = [](double v) { return num(std::round(v * 1000.0) / 1000.0); };
      std::string shares;
      size_t listed = 0, unused = 0;
      double rest = 0.0;
      for (size_t c : order) {
        if (share[c] <= 0.0) {
          ++unused;
        } else if (listed < kListed) {
          shares += (listed++ > 0 ? ", " : "") + original.clips[c].name + " " + rounded(share[c]);
        } else {
          rest += share[c];
        }
      }
      const size_t others = order.size() - listed - unused;
      if (others > 0) {
        shares += "; " + std::to_string(others) + " more clip" + (others == 1 ? "" : "s") + " " +
                  rounded(rest) + " in all";
      }
      if (unused > 0)
        shares += "; " + std::to_string(unused) + " clip" + (unused == 1 ? "" : "s") + " not used";
      std::fprintf(stderr, "mamm align: share of the output by clip: %s\n", shares.c_str());
    }
    // Past this point the outputs are written in full (BVH, plots, report), even if a signal comes.
    if (signals.received()) return interrupted("; nothing written");
    io::GltfOptions gltf;
    gltf.scale = gltf_scale.value_or(0.0);
    gltf.up = original.layout.up;  // the up axis the alignment used
    io::write_motion(out_path, out, gltf, aopt.thread_count());

    if (auto dir = args.get("--plots")) {
      std::error_code ec;
      fs::create_directories(*dir, ec);
      if (ec) throw io::IoError(*dir, 0, "cannot create the plots folder: " + ec.message());
      const patch::PatchSpec sy{aopt.patch, aopt.loop};
      report::write_heatmap(
          (fs::path(*dir) / "D_Y.png").string(), patch::self_distances(y.values, sy),
          {"D_Y: distances between the control's patches", "control patch", "control patch"});
      report::write_heatmap(
          (fs::path(*dir) / "D_Xout.png").string(), patch::self_distances(r.output, sy),
          {"D_Xout: distances between the output's patches", "output patch", "output patch"});
      report::write_heatmap((fs::path(*dir) / "plan.png").string(), r.plan,
                            {"plan T: weight of original patch j in output patch i",
                             "output patch i", "original patch j"});
    }
    if (auto rp = args.get("--report")) {
      nlohmann::json j = pipeline::report_json(original, control, opt, cons, outcome);
      j["output"]["path"] = out_path;
      io::write_file_atomically(*rp, j.dump(2) + "\n");
    }
    const motion::PhysicalQuality& ph = outcome.physical;
    // frames the pose speed limit held back behind the blend, when there were any
    const std::string held =
        outcome.limited_frames > 0
            ? ", " + std::to_string(outcome.limited_frames) + " frames held to the speed limit"
            : "";
    std::printf(
        "wrote %s: %d frames at %s fps (%.2f s of alignment; structure %.3f, fidelity %.3f, static "
        "%.3f; pops %d, flips %d, "
        "height outside %.3f, foot skate %.2fx the original's%s%s)\n",
        out_path.c_str(), out.frames(), num(fps).c_str(), r.seconds, q.structure, q.fidelity,
        q.static_frames, ph.pops, ph.flips,
        std::max(ph.root_height_outside, ph.lowest_height_outside), ph.foot_skate_ratio,
        original.feet.found() ? (opt.foot_lock ? ", feet locked" : "") : "; no feet found",
        held.c_str());
    if (signals.received()) return interrupted(" while writing; the outputs were written in full");
    return kExitOk;
  });
}

}  // namespace mamm::cli
