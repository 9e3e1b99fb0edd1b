// mamm stream: the control arrives on standard input while the aligned motion leaves on standard
// output, frame by frame (align::Stream; docs/streaming.md). The readers of the live input are
// here, at the CLI's edge: CSV rows, timed sketch points, raw float32 PCM.
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"
#include "mamm/align/stream.hpp"
#include "mamm/control/keyframes.hpp"
#include "mamm/control/mfcc.hpp"
#include "mamm/control/sketch_stream.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/motion/foot_lock.hpp"
#include "mamm/motion/physical_quality.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/stream_motion.hpp"
#include "option_flags.hpp"

namespace mamm::cli {
namespace {

const std::string kUsage =
    "usage: mamm stream --motion M.bvh --control-type wave|matrix|sketch|audio [--latency S]\n"
    "                   [--fps F] [--rate HZ] [--out F.bvh] [--foot-lock on|off]\n"
    "                   [--speed-limit X] [--keyframes K.json] [--realtime FILE]\n";

std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// StreamOptions' lookahead in seconds at RunOptions' fps (0.5 s: 15 frames at 30 fps).
double default_latency() { return align::StreamOptions{}.lookahead / pipeline::RunOptions{}.fps; }

std::vector<FlagSpec> stream_flags() {
  const align::StreamOptions d;
  return {
      {"--motion", "M.bvh", "the original motion (any rate; resampled to --fps)"},
      {"--control-type", "T",
       "what arrives on standard input: wave (one value per CSV row), matrix (D values per "
       "row), sketch (x,y,t rows, t in seconds) or audio (raw mono float32 PCM at --rate)"},
      {"--latency", "S",
       "lookahead in seconds: a frame is written at the latest S seconds of control after its "
       "own (default " +
           std::to_string(d.lookahead) +
           " frames at the default fps: " + shortest(default_latency()) + ")"},
      {"--fps", "F", "working rate: rows of wave/matrix input per second, output fps (default 30)"},
      {"--rate", "HZ", "audio: sample rate of the PCM input (required for audio)"},
      {"--hop", "N",
       "solve every N control frames, 1 to the lookahead (default " + std::to_string(d.hop) + ")"},
      {"--window", "S",
       "seconds of control each solve covers (default " + std::to_string(d.window / 30) +
           "; at least 2 lookaheads + 2 patches)"},
      {"--out", "F.bvh", "also write the complete BVH file when the stream ends (atomically)"},
      {"--foot-lock", "on|off",
       "on (default): planted feet held still. The lines written as the stream goes are locked "
       "frame by frame (a causal lock: a contact's spot is where the foot lands, the leg eased "
       "out over 4 frames after lift-off, a skimming foot lifted looking back only); --out is "
       "locked over the whole take, "
       "as mamm align does. off: neither; --out holds exactly the streamed lines"},
      {"--speed-limit", "X",
       "no frame's joints faster than X times the original's fastest frame (the pose falls "
       "behind the blend and catches up, frame by frame, as mamm align --speed-limit does); 0 "
       "to 10, 0 = off (default 1.2)"},
      {"--keyframes", "K.json",
       "soft, hard and negative keyframes (the format of mamm align --keyframes; output frames "
       "and times count the stream's control from its first frame, a \"control\" value is a raw "
       "control sample). A soft key given by an output frame acts once its control has arrived"},
      {"--realtime", "FILE",
       "read the control from FILE instead of standard input, played at its own rate (rows at "
       "--fps, sketch points at their times, audio at --rate)"},
  };
}

bool blank(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c == ' ' || c == '\t' || c == '\r'; });
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

// The comma-separated fields of a line as numbers; the first field that is not a finite number
// is returned in `bad` (1-based), 0 when all are.
std::vector<double> numbers(std::string_view line, int& bad) {
  std::vector<double> v;
  bad = 0;
  size_t at = 0;
  for (int field = 1;; ++field) {
    const size_t comma = line.find(',', at);
    const std::string_view f = trimmed(
        line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at));
    double x = 0.0;
    const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), x);
    if (f.empty() || ec != std::errc() || ptr != f.data() + f.size() || !std::isfinite(x)) {
      if (bad == 0) bad = field;
    }
    v.push_back(x);
    if (comma == std::string_view::npos) break;
    at = comma + 1;
  }
  return v;
}

bool none_numeric(std::string_view line) {
  size_t at = 0;
  for (;;) {
    const size_t comma = line.find(',', at);
    int bad = 0;
    numbers(line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at),
            bad);
    if (bad == 0) return false;
    if (comma == std::string_view::npos) return true;
    at = comma + 1;
  }
}

// Turns the bytes of the live input into control frames at the working rate.
class ControlReader {
 public:
  virtual ~ControlReader() = default;
  virtual void feed(std::string_view bytes) = 0;
  virtual void end() = 0;
  /// Frames completed since the last take (#frames by #dims).
  Eigen::MatrixXd take() {
    Eigen::MatrixXd out(static_cast<Eigen::Index>(rows_.size()), dims_ > 0 ? dims_ : 1);
    for (size_t i = 0; i < rows_.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = rows_[i];
    rows_.clear();
    return out;
  }

 protected:
  void emit(const Eigen::RowVectorXd& r) {
    dims_ = static_cast<int>(r.size());
    rows_.push_back(r);
  }
  int dims_ = 0;

 private:
  std::vector<Eigen::RowVectorXd> rows_;
};

// Lines of text: wave and matrix rows, sketch points. Blank lines and lines starting with '#'
// carry no values; the first line may be a header (no field is a number).
class LineReader : public ControlReader {
 public:
  explicit LineReader(std::string name) : name_(std::move(name)) {}
  void feed(std::string_view bytes) override {
    for (char c : bytes) {
      if (c == '\n') {
        ++line_;
        handle(partial_);
        partial_.clear();
      } else {
        partial_ += c;
      }
    }
  }
  void end() override {
    if (!partial_.empty()) {
      ++line_;
      handle(partial_);
      partial_.clear();
    }
    finish();
  }

 protected:
  virtual void values(const std::vector<double>& v, const std::string& text) = 0;
  virtual void pen_up() {}
  virtual void finish() {}
  [[noreturn]] void fail(const std::string& m) const { throw io::IoError(name_, line_, m); }
  int line_ = 0;

 private:
  void handle(const std::string& text) {
    const std::string_view t = trimmed(text);
    if (blank(t)) {
      pen_up();
      return;
    }
    if (t.front() == '#') return;
    int bad = 0;
    const std::vector<double> v = numbers(t, bad);
    if (bad != 0) {
      // The first line may be a header: none of its fields is a number.
      if (!seen_values_ && !header_seen_ && none_numeric(t)) {
        header_seen_ = true;
        return;
      }
      fail("field " + std::to_string(bad) + " is not a finite number: '" + std::string(t) + "'");
    }
    seen_values_ = true;
    values(v, std::string(t));
  }

  std::string name_;
  std::string partial_;
  bool seen_values_ = false, header_seen_ = false;
};

// wave: one value per row; matrix: the first row's count of values on every row.
class RowReader : public LineReader {
 public:
  RowReader(std::string name, bool wave) : LineReader(std::move(name)), wave_(wave) {}

 private:
  void values(const std::vector<double>& v, const std::string&) override {
    const int n = static_cast<int>(v.size());
    if (wave_ && n != 1) fail("a wave row has one value, got " + std::to_string(n));
    if (width_ == 0) width_ = n;
    if (n != width_) {
      fail("expected " + std::to_string(width_) + " values (as the first row), got " +
           std::to_string(n));
    }
    emit(Eigen::Map<const Eigen::RowVectorXd>(v.data(), n));
  }
  bool wave_;
  int width_ = 0;
};

// sketch: x,y,t points, t in seconds, not decreasing; blank lines between strokes, resampled
// as they arrive by control::SketchStream (frame k final once a point at or after its time has
// come; no smoothing and no centring).
class SketchReader : public LineReader {
 public:
  SketchReader(std::string name, double fps) : LineReader(std::move(name)), pen_(fps) {}

 private:
  void values(const std::vector<double>& v, const std::string&) override {
    if (v.size() != 3)
      fail("a sketch point is x,y,t (t in seconds), got " + std::to_string(v.size()) + " values");
    if (pen_.started() && v[2] < pen_.last_time()) {
      fail("time " + std::to_string(v[2]) + " s is before the previous point's " +
           std::to_string(pen_.last_time()) + " s");
    }
    const Eigen::MatrixXd rows = pen_.add(v[0], v[1], v[2]);
    for (Eigen::Index i = 0; i < rows.rows(); ++i) emit(rows.row(i));
  }
  control::SketchStream pen_;
};

// audio: raw mono float32 PCM (native byte order) at `rate` Hz, turned into 40 MFCC per frame
// (librosa's defaults, MfccOptions, with sample_rate = rate and the hop from fps). Frame t is
// centred on sample t·hop, computed from the n_fft samples around it (zero before the start, as
// the offline centred STFT pads) as soon as they have arrived; every frame alone, so the
// features do not depend on the chunks the bytes came in. top_db is off: the offline clip-wide
// floor (80 dB below the loudest cell) needs the whole clip.
class AudioReader : public ControlReader {
 public:
  AudioReader(std::string name, double rate, double fps) : name_(std::move(name)) {
    opt_.sample_rate = rate;
    opt_.fps = fps;
    opt_.top_db = 0.0;
    opt_.threads = 1;
    if (std::string m = opt_.validate(); !m.empty()) throw io::IoError(name_, 0, m);
    hop_ = opt_.hop();
    lead_ = (opt_.n_fft / 2 + hop_ - 1) / hop_;  // frames before the one wanted in a slice
  }
  void feed(std::string_view bytes) override {
    for (char c : bytes) {
      byte_[nbyte_++] = c;
      if (nbyte_ == 4) {
        float f = 0.0f;
        std::memcpy(&f, byte_, 4);
        nbyte_ = 0;
        if (!std::isfinite(f)) {
          throw io::IoError(name_, 0,
                            "sample " + std::to_string(received_) + " (byte " +
                                std::to_string(4 * received_) + ") is not a finite float32");
        }
        samples_.push_back(f);
        ++received_;
      }
    }
    // Frame t needs samples up to t·hop + n_fft/2.
    while (static_cast<long long>(next_) * hop_ + opt_.n_fft / 2 <= received_) frame(next_++);
    // Keep only what later frames read.
    const long long keep_from = static_cast<long long>(next_ - lead_) * hop_;
    if (keep_from - base_ > 1 << 16) {
      samples_.erase(samples_.begin(), samples_.begin() + (keep_from - base_));
      base_ = keep_from;
    }
  }
  void end() override {
    if (nbyte_ != 0) {
      throw io::IoError(name_, 0,
                        "the input ends in the middle of a float32 sample (" +
                            std::to_string(4 * received_ + nbyte_) + " bytes)");
    }
    // The offline count: 1 + floor(samples / hop); the last frames see zeros past the end.
    while (static_cast<long long>(next_) <= received_ / hop_) frame(next_++);
  }

 private:
  void frame(int t) {
    const long long start = static_cast<long long>(t - lead_) * hop_;
    const long long length = static_cast<long long>(lead_) * hop_ + opt_.n_fft / 2;
    std::vector<double> slice(static_cast<size_t>(length), 0.0);
    for (long long i = 0; i < length; ++i) {
      const long long g = start + i;
      if (g >= base_ && g < received_) slice[static_cast<size_t>(i)] = samples_[g - base_];
    }
    const Eigen::MatrixXd m = control::mfcc(slice, opt_);
    emit(m.row(lead_));
  }
  std::string name_;
  control::MfccOptions opt_;
  int hop_ = 735, lead_ = 2;
  char byte_[4] = {};
  int nbyte_ = 0;
  long long received_ = 0, base_ = 0;
  std::vector<float> samples_;
  int next_ = 0;
};

// The pieces of a control file with the time (seconds from the start) each would arrive at when
// played at its own rate (--realtime).
std::vector<std::pair<double, std::string>> paced(const std::string& text, const std::string& type,
                                                  double fps, double rate) {
  std::vector<std::pair<double, std::string>> out;
  if (type == "audio") {
    const size_t block = 4 * static_cast<size_t>(std::max(1.0, std::round(rate / fps)));
    for (size_t at = 0; at < text.size(); at += block)
      out.emplace_back(static_cast<double>(at / 4) / rate, text.substr(at, block));
    return out;
  }
  size_t at = 0;
  long long rows = 0;
  double t = 0.0, t0 = std::nan("");
  while (at < text.size()) {
    size_t nl = text.find('\n', at);
    if (nl == std::string::npos) nl = text.size() - 1;
    const std::string line = text.substr(at, nl - at + 1);
    at = nl + 1;
    std::string_view v(line);
    if (v.back() == '\n') v.remove_suffix(1);
    v = trimmed(v);
    if (!blank(v) && v.front() != '#') {
      int bad = 0;
      const std::vector<double> n = numbers(v, bad);
      if (type == "sketch") {
        if (bad == 0 && n.size() == 3) {
          if (std::isnan(t0)) t0 = n[2];
          t = std::max(t, n[2] - t0);
        }
      } else if (bad == 0) {
        t = static_cast<double>(rows++) / fps;
      }
    }
    out.emplace_back(t, line);
  }
  return out;
}

}  // namespace

int run_stream(const std::vector<std::string>& words) {
  return guarded("stream", kUsage, [&] {
    const std::vector<FlagSpec> flags = stream_flags();
    const Args args(words, flags);
    if (args.help()) {
      std::printf(
          "%s\nAligns the motion to a control that arrives while it runs: standard output gets "
          "the BVH\n"
          "header, then one MOTION line per output frame as soon as it is final (flushed per "
          "frame),\n"
          "its planted feet held still frame by frame (--foot-lock). The 'Frames:' line reads 0\n"
          "there (the count is not known while streaming); --out writes the complete file with "
          "its\n"
          "count at the end. See docs/streaming.md.\n\noptions:\n%s",
          kUsage.c_str(), format_flags(flags).c_str());
      return kExitOk;
    }
    if (!args.positional().empty())
      throw UsageError("unexpected argument '" + args.positional()[0] + "'");
    if (!args.has("--motion")) throw UsageError("missing --motion");
    if (!args.has("--control-type")) throw UsageError("missing --control-type");
    const std::string type = *args.get("--control-type");
    if (type != "wave" && type != "matrix" && type != "sketch" && type != "audio") {
      throw UsageError("--control-type must be wave, matrix, sketch or audio, got '" + type + "'");
    }
    pipeline::RunOptions opt;
    if (auto v = args.number("--fps", 1.0, 240.0)) opt.fps = *v;
    const double fps = opt.fps;
    const double latency = args.number("--latency", 0.001, 60.0).value_or(default_latency());
    std::optional<double> rate = args.number("--rate", 1000.0, 384000.0);
    if (type == "audio" && !rate) throw UsageError("--control-type audio needs --rate HZ");
    if (type != "audio" && rate) throw UsageError("--rate applies to audio only");
    align::StreamOptions so;
    so.lookahead = align::StreamOptions::frames_for(latency, fps);
    so.hop = std::min(so.hop, so.lookahead);
    if (auto v = args.number("--hop", 1, 10000)) so.hop = static_cast<int>(*v);
    so.window = std::max(align::StreamOptions::frames_for(4.0, fps),
                         2 * so.lookahead + 2 * opt.align.patch);
    if (auto v = args.number("--window", 0.01, 3600.0))
      so.window = align::StreamOptions::frames_for(*v, fps);
    if (std::string m = so.validate(opt.align.patch); !m.empty()) throw UsageError(m);
    const std::string motion_path = *args.get("--motion");
    const std::optional<std::string> out_path = args.get("--out");
    bool foot_lock = true;
    if (auto v = args.get("--foot-lock")) {
      if (*v != "on" && *v != "off")
        throw UsageError("option '--foot-lock' expects on or off, got '" + *v + "'");
      foot_lock = *v == "on";
    }
    if (auto v = args.number("--speed-limit", 0.0, 10.0)) opt.speed_limit = *v;

    const pipeline::PreparedOriginal original =
        pipeline::prepare_original(io::read_bvh(motion_path), opt, motion_path);
    align::Constraints cons;
    const std::optional<std::string> keys = args.get("--keyframes");
    // The stream's control is neither stretched nor normalised: frames count it as it arrives.
    if (keys) cons = control::load_keyframes(*keys, original.keyframe_timing(fps));
    align::Stream stream(original.X, opt.align, so, cons);
    // The streamed lines: decoded, speed-limited and their feet locked frame by frame from the
    // contact votes the stream carries (the original's contacts blended with its plan rows); the
    // --out file is locked over the whole take at the end.
    pipeline::StreamMotion shaped(original, opt.speed_limit, foot_lock);
    const bool lock = shaped.locking();
    const bool lock_out = lock && out_path;
    if (lock) stream.carry(shaped.contacts());
    if (!stream.ok()) {
      // The constructor's keyframe checks name the keyframe ("hard keyframe 2: ...").
      const bool about_keys = keys && stream.message().find("keyframe") != std::string::npos;
      throw io::IoError(about_keys ? *keys : motion_path, 0, stream.message());
    }

    const std::string in_name = args.has("--realtime") ? *args.get("--realtime") : "stdin";
    std::unique_ptr<ControlReader> reader;
    if (type == "wave" || type == "matrix") {
      reader = std::make_unique<RowReader>(in_name, type == "wave");
    } else if (type == "sketch") {
      reader = std::make_unique<SketchReader>(in_name, fps);
    } else {
      reader = std::make_unique<AudioReader>(in_name, *rate, fps);
    }

    motion::Motion whole;     // the frames as blended (--out)
    motion::Motion streamed;  // as written to standard output (--out with the lock: its figures)
    Eigen::MatrixXd votes;    // whole's contact votes (lock_out)
    std::optional<io::BvhFrameWriter> writer;
    auto append = [](motion::Motion& to, const motion::Motion& part) {
      if (to.frames() == 0) {
        to = part;
        return;
      }
      const int r = to.frames();
      to.translations.conservativeResize(r + part.frames(), Eigen::NoChange);
      to.translations.bottomRows(part.frames()) = part.translations;
      to.rotations.insert(to.rotations.end(), part.rotations.begin(), part.rotations.end());
    };
    auto write_frames = [&](const Eigen::MatrixXd& features) {
      Eigen::MatrixXd v;
      if (lock) v = stream.pull_carried().cwiseMax(0.0).cwiseMin(1.0);
      if (lock_out) {
        votes.conservativeResize(votes.rows() + v.rows(), v.cols());
        votes.bottomRows(v.rows()) = v;
      }
      if (features.rows() == 0) return;
      motion::Motion part;  // decoded and speed-limited, before the lock (--out)
      const motion::Motion shown = shaped.next(features, v, &part);
      if (!writer) {
        writer.emplace(shown);
        const std::string head = writer->header(0);
        std::fwrite(head.data(), 1, head.size(), stdout);
      }
      const std::string text = writer->lines(shown);
      for (size_t at = 0; at < text.size();) {
        const size_t nl = text.find('\n', at);
        std::fwrite(text.data() + at, 1, nl + 1 - at, stdout);
        std::fflush(stdout);
        at = nl + 1;
      }
      if (out_path) append(whole, part);
      if (lock_out) append(streamed, shown);
    };
    auto check = [&](align::AlignStatus st) {
      if (st != align::AlignStatus::Success)
        throw io::IoError(in_name, 0,
                          "frame " + std::to_string(stream.received()) + ": " + stream.message());
    };
    auto deliver = [&](std::string_view bytes) {
      reader->feed(bytes);
      const Eigen::MatrixXd rows = reader->take();
      if (rows.rows() > 0) check(stream.push(rows));
      write_frames(stream.pull());
    };

    if (args.has("--realtime")) {
      const std::string text = io::read_file(in_name);
      const auto start = std::chrono::steady_clock::now();
      for (const auto& [t, piece] : paced(text, type, fps, rate.value_or(0.0))) {
        std::this_thread::sleep_until(start + std::chrono::duration<double>(t));
        deliver(piece);
      }
    } else {
      std::vector<char> buf(1 << 14);
      for (;;) {
        const ssize_t n = ::read(0, buf.data(), buf.size());
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw io::IoError("stdin", 0, std::strerror(errno));
        if (n == 0) break;
        deliver(std::string_view(buf.data(), static_cast<size_t>(n)));
      }
    }
    reader->end();
    const Eigen::MatrixXd rows = reader->take();
    if (rows.rows() > 0) check(stream.push(rows));
    check(stream.finish());
    write_frames(stream.pull());
    std::string locked;
    if (lock_out && whole.frames() == votes.rows()) {
      motion::FootLockOptions fl;
      fl.swing = original.swing;
      const motion::UpAxis& up = original.layout.up;
      const motion::PhysicalQuality before =
          motion::physical_quality(whole, original.motion, original.feet, up, false);
      const motion::PhysicalQuality live =
          motion::physical_quality(streamed, original.motion, original.feet, up, false);
      whole = motion::foot_lock(whole, original.feet, votes, up, fl);
      const motion::PhysicalQuality after =
          motion::physical_quality(whole, original.motion, original.feet, up, false);
      char text[320];
      std::snprintf(text, sizeof(text),
                    " (feet locked: foot skate %.2fx the original's, %.2fx unlocked; pops %d, "
                    "flips %d; the streamed lines, locked as they went: %.2fx, pops %d, flips %d)",
                    after.foot_skate_ratio, before.foot_skate_ratio, after.pops, after.flips,
                    live.foot_skate_ratio, live.pops, live.flips);
      locked = text;
    }
    if (out_path) io::write_bvh(*out_path, whole);
    std::fprintf(stderr, "mamm stream: %d frames at %g fps, lookahead %d frames (%g s)%s%s%s\n",
                 stream.emitted(), fps, so.lookahead, so.lookahead / fps,
                 out_path ? ", wrote " : "", out_path ? out_path->c_str() : "", locked.c_str());
    return kExitOk;
  });
}

}  // namespace mamm::cli
