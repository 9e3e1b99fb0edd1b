// mamm control (show a control exactly as the aligner sees it) and mamm make-control (generate
// waveforms and label strips).
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "mamm/control/generate.hpp"
#include "mamm/control/load.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/report/lineplot.hpp"
#include "option_flags.hpp"

namespace mamm::cli {
namespace {

std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

const std::string kControlUsage =
    "usage: mamm control FILE --out Y.csv [--control-type T] [--fps F] [--plot Y.png]\n";
std::vector<FlagSpec> control_flags() {
  std::vector<FlagSpec> f = {
      {"--out", "Y.csv", "write the control as CSV: one frame per row, one column per dimension"}};
  for (FlagSpec& o : option_flags({"control_type", "fps", "control_fps", "seconds", "sigma",
                                   "control_range", "standardize"})) {
    f.push_back(std::move(o));
  }
  f.push_back({"--plot", "Y.png", "also draw the control as a PNG line plot"});
  return f;
}

const std::string kMakeUsage =
    "usage: mamm make-control wave --out W.json [--shape sine|square|triangle] [--freq F[,F2...]] "
    "[--seconds S]\n"
    "                                 [--fps F] [--amplitude A] [--center-alternate A] "
    "[--center-period P]\n"
    "       mamm make-control labels --pattern \"walk:2s jump:1s walk:60\" --out L.txt [--fps F] "
    "[--repeat N]\n";

std::vector<FlagSpec> make_flags() {
  const control::WaveSpec d;
  return {
      {"--out", "FILE", "the output file (JSON for waves, labels text for labels)"},
      {"--shape", "S", "sine, square or triangle (default sine)"},
      {"--freq", "F[,F2...]",
       "frequencies in Hz; several split the duration in equal parts (default " +
           shortest(d.frequencies[0]) + ")"},
      {"--seconds", "S", "duration (default " + shortest(d.seconds) + ")"},
      {"--fps", "F", "sample rate (default " + shortest(d.fps) + ")"},
      {"--amplitude", "A",
       "peak deviation from the centre (default " + shortest(d.amplitude) + ")"},
      {"--center-alternate", "A", "the centre alternates between +A and -A (default 0: fixed)"},
      {"--center-period", "P",
       "seconds between centre flips (default " + shortest(d.center_period) + ")"},
      {"--pattern", "SEGMENTS",
       "labels: segments LABEL:COUNT, counts in frames or seconds with 's'"},
      {"--repeat", "N", "labels: repeat the pattern N times (default 1)"},
  };
}

}  // namespace

int run_control(const std::vector<std::string>& words) {
  return guarded("control", kControlUsage, [&] {
    const std::vector<FlagSpec> flags = control_flags();
    const Args args(words, flags);
    if (args.help()) {
      std::printf(
          "%s\nWrites the control exactly as mamm align will see it (resampled to the working "
          "rate,\n"
          "normalised where the kind says so), so you can check what the tool heard or "
          "saw.\n\noptions:\n%s",
          kControlUsage.c_str(), format_flags(flags).c_str());
      return kExitOk;
    }
    if (args.positional().size() != 1) throw UsageError("expected one control file");
    if (!args.has("--out")) throw UsageError("missing --out");
    const std::string& path = args.positional()[0];
    const pipeline::RunOptions opt = options_from_flags(args);
    const double fps = opt.fps;
    const control::Sequence y = pipeline::load_control(path, opt);
    std::string csv;
    if (!y.labels.empty()) {
      for (size_t i = 0; i < y.labels.size(); ++i) {
        if (i) csv += ',';
        csv += y.labels[i];
      }
      csv += "\n";
    }
    for (Eigen::Index f = 0; f < y.values.rows(); ++f) {
      for (Eigen::Index d = 0; d < y.values.cols(); ++d) {
        if (d) csv += ',';
        csv += shortest(y.values(f, d));
      }
      csv += "\n";
    }
    io::write_file_atomically(*args.get("--out"), csv);
    if (auto plot = args.get("--plot")) report::write_line_plot(*plot, y.values);
    std::printf("wrote %s: %s control, %d frames x %d dims at %s fps\n", args.get("--out")->c_str(),
                y.kind.c_str(), y.frames(), y.dims(), shortest(fps).c_str());
    return kExitOk;
  });
}

int run_make_control(const std::vector<std::string>& words) {
  const std::vector<FlagSpec> flags = make_flags();
  return guarded("make-control", kMakeUsage, [&] {
    const Args args(words, flags);
    if (args.help()) {
      std::printf(
          "%s\nGenerates controls: the paper's Fig. 6 waveforms (a sine whose frequency changes, a "
          "sine\n"
          "whose centre alternates) and label strips.\n\noptions:\n%s",
          kMakeUsage.c_str(), format_flags(flags).c_str());
      return kExitOk;
    }
    if (args.positional().size() != 1) throw UsageError("expected 'wave' or 'labels'");
    if (!args.has("--out")) throw UsageError("missing --out");
    const std::string what = args.positional()[0];
    const std::string out = *args.get("--out");
    if (what == "wave") {
      for (const char* f : {"--pattern", "--repeat"}) {
        if (args.has(f)) throw UsageError(std::string(f) + " applies to labels, not waves");
      }
      control::WaveSpec spec;
      if (auto s = args.get("--shape")) {
        try {
          spec.shape = control::parse_wave_shape(*s);
        } catch (const std::invalid_argument& e) {
          throw UsageError(e.what());
        }
      }
      if (auto f = args.get("--freq")) {
        spec.frequencies.clear();
        std::stringstream ss(*f);
        for (std::string part; std::getline(ss, part, ',');) {
          double v = 0;
          const auto [ptr, ec] = std::from_chars(part.data(), part.data() + part.size(), v);
          if (part.empty() || ec != std::errc() || ptr != part.data() + part.size() || !(v > 0) ||
              v > 1000) {
            throw UsageError(
                "option '--freq' expects frequencies in Hz from 0 to 1000 separated by commas, got "
                "'" +
                *f + "'");
          }
          spec.frequencies.push_back(v);
        }
      }
      if (auto v = args.number("--seconds", 0.1, 36000.0)) spec.seconds = *v;
      if (auto v = args.number("--fps", 1.0, 1000.0)) spec.fps = *v;
      if (auto v = args.number("--amplitude", -1e6, 1e6)) spec.amplitude = *v;
      if (auto v = args.number("--center-alternate", -1e6, 1e6)) spec.center_alternate = *v;
      if (auto v = args.number("--center-period", 0.01, 36000.0)) spec.center_period = *v;
      const control::Sequence w = control::make_wave(spec);
      io::write_file_atomically(out, control::wave_json(w));
      std::printf("wrote %s: %d samples at %s fps\n", out.c_str(), w.frames(),
                  shortest(w.fps).c_str());
      return kExitOk;
    }
    if (what == "labels") {
      for (const char* f : {"--shape", "--freq", "--amplitude", "--center-alternate",
                            "--center-period", "--seconds"}) {
        if (args.has(f)) throw UsageError(std::string(f) + " applies to waves, not labels");
      }
      if (!args.has("--pattern")) throw UsageError("missing --pattern");
      const double fps = args.number("--fps", 1.0, 1000.0).value_or(30.0);
      const int repeat = static_cast<int>(args.number("--repeat", 1, 10000).value_or(1));
      std::string text;
      for (int r = 0; r < repeat; ++r) {
        if (r) text += ' ';
        text += *args.get("--pattern");
      }
      const control::Sequence l = control::parse_labels(text, "--pattern", fps);
      io::write_file_atomically(out, control::labels_text(l));
      std::printf("wrote %s: %d frames, %d labels at %s fps\n", out.c_str(), l.frames(), l.dims(),
                  shortest(fps).c_str());
      return kExitOk;
    }
    throw UsageError("expected 'wave' or 'labels', got '" + what + "'");
  });
}

}  // namespace mamm::cli
