#include "mamm/io/read_bvh.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "decimal.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/motion/rotation.hpp"
#include "parallel/workers.hpp"

namespace mamm::io {
namespace {

using motion::Channel;
using motion::Joint;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\v' || c == '\f'; }

/// The index of the first '\r' or '\n' at or after `pos` in `text` (text.size() if none). Two
/// memchr scans: std::string_view::find_first_of("\r\n") calls memchr on its two-character set
/// once per character of the text, which was half of parsing a 1.5 MB BVH file.
size_t line_end(std::string_view text, size_t pos) {
  const char* begin = text.data() + pos;
  const size_t n = text.size() - pos;
  const void* nl = std::memchr(begin, '\n', n);
  const size_t to_nl =
      nl == nullptr ? n : static_cast<size_t>(static_cast<const char*>(nl) - begin);
  const void* cr = std::memchr(begin, '\r', to_nl);
  return pos + (cr == nullptr ? to_nl : static_cast<size_t>(static_cast<const char*>(cr) - begin));
}

// Splits text into lines on LF, CRLF or CR, counting lines from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") text_.remove_prefix(3);  // UTF-8 byte order mark
  }
  // Next line (without its ending); false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const size_t stop = line_end(text_, pos_);
    line = text_.substr(pos_, stop - pos_);
    pos_ = stop;
    if (pos_ < text_.size()) {
      if (text_[pos_] == '\r' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '\n') ++pos_;
      ++pos_;
    }
    ++line_no_;
    return true;
  }
  // Next line holding anything but white space.
  bool next_nonblank(std::string_view& line) {
    while (next(line)) {
      if (std::any_of(line.begin(), line.end(), [](char c) { return !is_space(c); })) return true;
    }
    return false;
  }
  int line() const { return line_no_; }
  size_t remaining() const { return text_.size() - pos_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_no_ = 0;
};

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Parses a whole token as a double; false if it is not entirely a number.
bool to_double(std::string_view tok, double& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  return parse_decimal(tok, v);
}

bool parse_channel(std::string_view tok, Channel& c) {
  static constexpr std::pair<std::string_view, Channel> kNames[] = {
      {"Xposition", Channel::Xposition}, {"Yposition", Channel::Yposition},
      {"Zposition", Channel::Zposition}, {"Xrotation", Channel::Xrotation},
      {"Yrotation", Channel::Yrotation}, {"Zrotation", Channel::Zrotation}};
  for (const auto& [name, ch] : kNames) {
    if (tok == name) {
      c = ch;
      return true;
    }
  }
  return false;
}

// Frame values from which a file's frame lines are read on several threads: below, waking the
// pool's threads costs more than they save.
constexpr long long kThreadedValues = 1 << 15;

class Parser {
 public:
  Parser(std::string_view text, const std::string& name, const BvhLimits& limits,
         std::vector<std::string>* warnings, int threads)
      : lines_(text),
        name_(name),
        limits_(limits),
        warnings_(warnings),
        threads_(std::clamp(threads, 1, 64)) {}

  motion::Motion run() {
    parse_hierarchy();
    return parse_motion();
  }

 private:
  [[noreturn]] void fail(const std::string& msg) const { throw IoError(name_, lines_.line(), msg); }
  [[noreturn]] void fail_at(int line, const std::string& msg) const {
    throw IoError(name_, line, msg);
  }

  double number(std::string_view tok, const std::string& what) const {
    double v = 0.0;
    if (!to_double(tok, v)) fail(what + " '" + std::string(tok) + "' is not a number");
    if (!std::isfinite(v)) fail(what + " is not finite ('" + std::string(tok) + "')");
    return v;
  }

  // One open '{' block: a joint, or the End Site of a joint.
  struct Block {
    int joint;
    bool end_site;
    int line;
  };
  // A ROOT / JOINT / End Site line waiting for its '{'.
  struct Pending {
    int joint = -1;
    bool end_site = false;
    int line = 0;
    bool active = false;
  };

  void open_pending() {
    if (!pending_.active) fail("'{' without a ROOT, JOINT or End Site line before it");
    stack_.push_back({pending_.joint, pending_.end_site, pending_.line});
    pending_.active = false;
  }

  // Handles "ROOT name", "JOINT name" (a trailing '{' on the same line opens the block).
  void start_joint(std::string_view keyword, std::string_view line) {
    if (pending_.active)
      fail("expected '{' after the line " + std::to_string(pending_.line) + " item, found " +
           std::string(keyword));
    const bool root = keyword == "ROOT";
    if (root && !skel_.joints.empty()) fail("a second ROOT: only one ROOT hierarchy is supported");
    if (!root && skel_.joints.empty()) fail("JOINT before any ROOT");
    if (!root && (stack_.empty() || stack_.back().end_site)) {
      fail("JOINT outside a joint's braces (expected it inside the '{ }' of its parent)");
    }
    if (skel_.size() >= limits_.max_joints) {
      fail("more than " + std::to_string(limits_.max_joints) + " joints (the reader's limit)");
    }
    std::string_view rest = trim(line.substr(line.find(keyword) + keyword.size()));
    bool brace = false;
    if (!rest.empty() && rest.back() == '{') {
      rest = trim(rest.substr(0, rest.size() - 1));
      brace = true;
    }
    if (rest.empty()) fail(std::string(keyword) + " without a name");
    if (rest.find_first_of("{}") != std::string_view::npos) {
      fail(std::string(keyword) + " name '" + std::string(rest) +
           "' contains a brace (expected the name, then '{')");
    }
    Joint j;
    j.name = std::string(rest);
    j.parent = root ? -1 : stack_.back().joint;
    skel_.joints.push_back(std::move(j));
    pending_ = {skel_.size() - 1, false, lines_.line(), true};
    if (brace) open_pending();
  }

  void parse_hierarchy() {
    std::string_view line;
    if (!lines_.next_nonblank(line)) fail_at(0, "empty file (expected 'HIERARCHY')");
    if (trim(line) != "HIERARCHY")
      fail("expected 'HIERARCHY', found '" + std::string(trim(line)) + "'");
    while (lines_.next_nonblank(line)) {
      const std::vector<std::string_view> tok = split(line);
      const std::string_view k = tok[0];
      if (k == "ROOT" || k == "JOINT") {
        start_joint(k, line);
      } else if (k == "End" && tok.size() >= 2 && tok[1] == "Site") {
        if (pending_.active) fail("expected '{' after line " + std::to_string(pending_.line));
        if (stack_.empty() || stack_.back().end_site) fail("End Site outside a joint's braces");
        pending_ = {stack_.back().joint, true, lines_.line(), true};
        if (tok.size() >= 3 && tok[2] == "{") open_pending();
      } else if (k == "{") {
        open_pending();
      } else if (k == "}") {
        if (pending_.active)
          fail("expected '{' after line " + std::to_string(pending_.line) + ", found '}'");
        if (stack_.empty()) fail("unbalanced braces: '}' without a matching '{'");
        stack_.pop_back();
      } else if (k == "OFFSET") {
        if (pending_.active)
          fail("expected '{' after line " + std::to_string(pending_.line) + ", found OFFSET");
        if (stack_.empty()) fail("OFFSET outside a joint's braces");
        if (tok.size() != 4)
          fail("OFFSET needs 3 numbers, found " + std::to_string(tok.size() - 1));
        Eigen::Vector3d o;
        for (int a = 0; a < 3; ++a) o[a] = number(tok[a + 1], "OFFSET value");
        const Block& b = stack_.back();
        if (b.end_site) {
          skel_.joints[b.joint].end_site = o;
        } else {
          skel_.joints[b.joint].offset = o;
        }
      } else if (k == "CHANNELS") {
        if (pending_.active)
          fail("expected '{' after line " + std::to_string(pending_.line) + ", found CHANNELS");
        if (stack_.empty() || stack_.back().end_site) fail("CHANNELS outside a joint's braces");
        parse_channels(tok);
      } else if (k == "MOTION") {
        if (skel_.joints.empty()) fail("MOTION before any ROOT (expected a HIERARCHY with a ROOT)");
        if (pending_.active)
          fail("expected '{' after line " + std::to_string(pending_.line) + ", found MOTION");
        if (!stack_.empty()) {
          const Block& b = stack_.back();
          fail_at(b.line, std::string("unbalanced braces: the block of ") +
                              (b.end_site ? "the End Site of '" : "'") +
                              skel_.joints[b.joint].name +
                              "' opened here is not closed before MOTION");
        }
        return;
      } else {
        fail("unexpected '" + std::string(k) +
             "' (expected ROOT, JOINT, End Site, OFFSET, CHANNELS, '{', '}' or MOTION)");
      }
    }
    if (skel_.joints.empty()) fail("file ends without a ROOT (expected a HIERARCHY with a ROOT)");
    if (!stack_.empty()) {
      const Block& b = stack_.back();
      fail_at(b.line, "unbalanced braces: the block of '" + skel_.joints[b.joint].name +
                          "' opened here is never closed");
    }
    fail("no MOTION section (expected 'MOTION' after the hierarchy)");
  }

  void parse_channels(const std::vector<std::string_view>& tok) {
    if (tok.size() < 2) fail("CHANNELS needs a count");
    double count = 0.0;
    if (!to_double(tok[1], count) || count != std::floor(count) || count < 0 || count > 6) {
      fail("CHANNELS count '" + std::string(tok[1]) + "' is not a whole number from 0 to 6");
    }
    const size_t n = static_cast<size_t>(count);
    if (tok.size() - 2 != n) {
      fail("CHANNELS declares " + std::to_string(n) + " channels but lists " +
           std::to_string(tok.size() - 2));
    }
    Joint& j = skel_.joints[stack_.back().joint];
    if (!j.channels.empty()) fail("a second CHANNELS line for joint '" + j.name + "'");
    for (size_t i = 0; i < n; ++i) {
      Channel c{};
      if (!parse_channel(tok[i + 2], c)) {
        fail("unknown channel '" + std::string(tok[i + 2]) +
             "' (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)");
      }
      if (std::find(j.channels.begin(), j.channels.end(), c) != j.channels.end()) {
        fail("channel " + std::string(tok[i + 2]) + " listed twice for joint '" + j.name + "'");
      }
      j.channels.push_back(c);
    }
  }

  // "Frames: N" / "Frame Time: T" (tolerating "Frames:N").
  std::string_view header_value(std::string_view line, std::string_view key) {
    line = trim(line);
    if (line.substr(0, key.size()) != key) {
      fail("expected '" + std::string(key) + " ...', found '" + std::string(line) + "'");
    }
    std::string_view v = trim(line.substr(key.size()));
    if (v.empty()) fail("'" + std::string(key) + "' without a value");
    return v;
  }

  motion::Motion parse_motion() {
    const int channels = skel_.channel_count();
    if (channels == 0) fail("the hierarchy declares no channels, so frames cannot hold any values");
    std::string_view line;
    if (!lines_.next_nonblank(line)) fail("file ends after MOTION (expected 'Frames: N')");
    const std::string_view fv = header_value(line, "Frames:");
    double frames_d = 0.0;
    if (!to_double(fv, frames_d) || frames_d != std::floor(frames_d)) {
      fail("'Frames: " + std::string(fv) + "' is not a whole number");
    }
    if (frames_d < 1) fail("'Frames: " + std::string(fv) + "': a motion needs at least one frame");
    // A frame line holds `channels` values, each at least one character plus a separator or line
    // end, so the rest of the file bounds how many frames it can really hold.
    const double room = static_cast<double>(lines_.remaining()) / (2.0 * channels) + 1.0;
    if (frames_d > room || frames_d > static_cast<double>(limits_.max_frames)) {
      fail("'Frames: " + std::string(fv) +
           "' is too large to be real (the rest of the file has room for at most " +
           std::to_string(static_cast<long long>(room)) + " frame lines, the reader's limit is " +
           std::to_string(limits_.max_frames) + ")");
    }
    const int frames = static_cast<int>(frames_d);
    if (!lines_.next_nonblank(line)) fail("file ends after 'Frames:' (expected 'Frame Time: T')");
    const std::string_view tv = header_value(line, "Frame Time:");
    double dt = 0.0;
    if (!to_double(tv, dt) || !std::isfinite(dt))
      fail("'Frame Time: " + std::string(tv) + "' is not a number");
    if (dt <= 0.0) fail("'Frame Time: " + std::string(tv) + "' must be positive");
    static_assert(kMinFrameTime == 1e-6 && kMaxFrameTime == 3600.0,
                  "the message below names the range");
    if (dt < kMinFrameTime || dt > kMaxFrameTime) {
      fail("'Frame Time: " + std::string(tv) +
           "' is outside the supported 0.000001 to 3600 s per frame (1000000 fps to one frame an "
           "hour)");
    }

    motion::Motion m;
    m.skeleton = std::move(skel_);
    m.fps = 1.0 / dt;
    // Exporters round Frame Time (".0083333" for 120 fps); read such a value as the whole rate it
    // stands for when it is within 0.01 % of one.
    if (const double whole = std::round(m.fps);
        whole >= 1.0 && std::abs(m.fps - whole) <= 1e-4 * whole) {
      m.fps = whole;
    }
    m.resize(frames);
    const int nj = m.joints();
    std::vector<std::vector<int>> axes(nj);
    for (int j = 0; j < nj; ++j) axes[j] = m.skeleton.joints[j].rotation_axes();

    // The frame lines first (a memchr scan), then their numbers by fixed chunks of frames on up to
    // threads_ threads: each line is read on its own, so the motion is the same for any count.
    // Errors are reported in the file's order: the first bad line of the first chunk that has one,
    // and a file that ends early only when the lines it has are good.
    std::vector<std::string_view> frame_lines(static_cast<size_t>(frames));
    std::vector<int> line_numbers(static_cast<size_t>(frames));
    int have = 0;
    for (; have < frames && lines_.next_nonblank(line); ++have) {
      frame_lines[static_cast<size_t>(have)] = line;
      line_numbers[static_cast<size_t>(have)] = lines_.line();
    }
    constexpr int kChunkFrames = 64;
    const int chunks = (have + kChunkFrames - 1) / kChunkFrames;
    std::vector<std::optional<IoError>> errors(static_cast<size_t>(chunks));
    const bool threaded = static_cast<long long>(have) * channels >= kThreadedValues;
    parallel::for_chunks(chunks, threaded ? threads_ : 1, [&](int chunk) {
      std::vector<double> values(static_cast<size_t>(channels));
      std::vector<double> angles;
      const int f1 = std::min(have, (chunk + 1) * kChunkFrames);
      for (int f = chunk * kChunkFrames; f < f1; ++f) {
        try {
          read_frame_line(frame_lines[static_cast<size_t>(f)], f,
                          line_numbers[static_cast<size_t>(f)], values);
        } catch (const IoError& e) {
          errors[static_cast<size_t>(chunk)] = e;
          return;
        }
        size_t v = 0;
        for (int j = 0; j < nj; ++j) {
          const Joint& joint = m.skeleton.joints[j];
          angles.clear();
          for (Channel c : joint.channels) {
            const double x = values[v++];
            if (motion::is_rotation(c)) {
              angles.push_back(x);
            } else {
              m.translations(f, 3 * j + motion::channel_axis(c)) = x;
            }
          }
          if (!angles.empty()) m.rotation(f, j) = motion::euler_to_quaternion(axes[j], angles);
        }
      }
    });
    for (const std::optional<IoError>& e : errors) {
      if (e) throw *e;
    }
    if (have < frames) {
      fail("file ends after " + std::to_string(have) + " frame lines, but 'Frames:' declares " +
           std::to_string(frames));
    }
    // More frame lines than declared: three.js' BVHLoader reads the declared count and ignores the
    // rest, so a file that loads there (Boxing_Toes.bvh of assimp's test models has one extra
    // line) loads here too, with a warning naming the first line left out.
    if (lines_.next_nonblank(line)) {
      const int first_extra = lines_.line();
      long long extra = 1;
      while (lines_.next_nonblank(line)) ++extra;
      if (warnings_ != nullptr) {
        warnings_->push_back(name_ + ":" + std::to_string(first_extra) + ": " +
                             std::to_string(extra) + " more frame line" + (extra == 1 ? "" : "s") +
                             " than 'Frames: " + std::to_string(frames) +
                             "' declares, from this line on; read the first " +
                             std::to_string(frames) + (frames == 1 ? " frame" : " frames") +
                             ", as three.js' BVHLoader does");
      }
    }
    return m;
  }

  void read_frame_line(std::string_view line, int frame, int line_number,
                       std::vector<double>& values) const {
    size_t count = 0;
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && is_space(line[i])) ++i;
      const size_t start = i;
      while (i < line.size() && !is_space(line[i])) ++i;
      if (i == start) break;
      if (count < values.size()) {
        const std::string_view tok = line.substr(start, i - start);
        double x = 0.0;
        if (!to_double(tok, x)) {
          fail_at(line_number, "value " + std::to_string(count + 1) + " of frame " +
                                   std::to_string(frame + 1) + " ('" + std::string(tok) +
                                   "') is not a number");
        }
        if (!std::isfinite(x)) {
          fail_at(line_number, "value " + std::to_string(count + 1) + " of frame " +
                                   std::to_string(frame + 1) + " is not finite ('" +
                                   std::string(tok) + "')");
        }
        values[count] = x;
      }
      ++count;
    }
    if (count != values.size()) {
      fail_at(line_number, "expected " + std::to_string(values.size()) + " values on frame line " +
                               std::to_string(frame + 1) + ", found " + std::to_string(count));
    }
  }

  LineReader lines_;
  const std::string& name_;
  BvhLimits limits_;
  std::vector<std::string>* warnings_;
  int threads_ = 1;
  motion::Skeleton skel_;
  std::vector<Block> stack_;
  Pending pending_;
};

}  // namespace

motion::Motion parse_bvh(std::string_view text, const std::string& name, const BvhLimits& limits,
                         std::vector<std::string>* warnings, int threads) {
  return Parser(text, name, limits, warnings, threads).run();
}

motion::Motion read_bvh(const std::string& path, const BvhLimits& limits,
                        std::vector<std::string>* warnings, int threads) {
  const std::string text = read_file(path);
  return parse_bvh(text, path, limits, warnings, threads);
}

}  // namespace mamm::io
