#include "mamm/control/load.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "mamm/control/audio.hpp"
#include "mamm/control/sketch.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/features.hpp"

namespace mamm::control {
namespace {

using io::IoError;

// Lines of a text file (LF, CRLF or CR), numbered from 1.
std::vector<std::string_view> split_lines(std::string_view text) {
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
  std::vector<std::string_view> lines;
  size_t pos = 0;
  while (pos <= text.size()) {
    const size_t end = text.find_first_of("\r\n", pos);
    if (end == std::string_view::npos) {
      if (pos < text.size()) lines.push_back(text.substr(pos));
      break;
    }
    lines.push_back(text.substr(pos, end - pos));
    pos = end + ((text[end] == '\r' && end + 1 < text.size() && text[end + 1] == '\n') ? 2 : 1);
  }
  return lines;
}

std::string_view trim(std::string_view s);

}  // namespace

int json_error_line(std::string_view text, size_t byte) {
  byte = std::min(byte, text.size());
  return 1 + static_cast<int>(std::count(
                 text.begin(), text.begin() + static_cast<long>(byte ? byte - 1 : 0), '\n'));
}

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool parse_number(std::string_view tok, double& v) {
  tok = trim(tok);
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && ptr == tok.data() + tok.size();
}

// Splits a CSV row on commas, or on whitespace when it has no comma.
std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> out;
  if (line.find(',') != std::string_view::npos) {
    size_t pos = 0;
    while (true) {
      const size_t c = line.find(',', pos);
      out.push_back(
          trim(line.substr(pos, c == std::string_view::npos ? std::string_view::npos : c - pos)));
      if (c == std::string_view::npos) break;
      pos = c + 1;
    }
  } else {
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      const size_t s = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i > s) out.push_back(line.substr(s, i - s));
    }
  }
  return out;
}

bool skip_line(std::string_view line) {
  line = trim(line);
  return line.empty() || line.front() == '#';
}

// Rows of numbers from a CSV/text file. A first non-comment line that is not numeric is a header.
Eigen::MatrixXd read_numeric_rows(const std::string& path, const std::string& text) {
  const std::vector<std::string_view> lines = split_lines(text);
  std::vector<double> data;
  long long rows = 0;
  size_t width = 0;
  bool first = true;
  for (size_t li = 0; li < lines.size(); ++li) {
    if (skip_line(lines[li])) continue;
    const std::vector<std::string_view> f = split_fields(lines[li]);
    std::vector<double> vals(f.size());
    bool numeric = true;
    for (size_t i = 0; i < f.size() && numeric; ++i) numeric = parse_number(f[i], vals[i]);
    // A header names its columns: every field starts with a letter, '_' or a quote. Anything
    // else that is not a number ("0.x1") is an error, even on the first line.
    const bool header = std::all_of(f.begin(), f.end(), [](std::string_view x) {
      return !x.empty() && (std::isalpha(static_cast<unsigned char>(x.front())) ||
                            x.front() == '_' || x.front() == '"');
    });
    if (first && !numeric && header) {
      first = false;
      continue;
    }
    first = false;
    const int line_no = static_cast<int>(li + 1);
    for (size_t i = 0; i < f.size(); ++i) {
      if (!parse_number(f[i], vals[i])) {
        throw IoError(
            path, line_no,
            "value " + std::to_string(i + 1) + " ('" + std::string(f[i]) + "') is not a number");
      }
      if (!std::isfinite(vals[i])) {
        throw IoError(
            path, line_no,
            "value " + std::to_string(i + 1) + " is not finite ('" + std::string(f[i]) + "')");
      }
    }
    if (width == 0) width = f.size();
    if (f.size() != width) {
      throw IoError(path, line_no,
                    "expected " + std::to_string(width) + " values (as on the first row), found " +
                        std::to_string(f.size()));
    }
    if (++rows > kMaxControlFrames) {
      throw IoError(path, line_no,
                    "more than " + std::to_string(kMaxControlFrames) + " rows (the control limit)");
    }
    data.insert(data.end(), vals.begin(), vals.end());
  }
  if (rows == 0) throw IoError(path, 0, "no values (expected one row of numbers per frame)");
  Eigen::MatrixXd m(rows, static_cast<Eigen::Index>(width));
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) m(r, c) = data[static_cast<size_t>(r) * width + c];
  }
  return m;
}

std::string extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

void check_fps(const std::string& path, double fps, const char* what) {
  if (!(fps > 0.0) || !std::isfinite(fps) || fps > 10000.0) {
    throw IoError(path, 0,
                  std::string(what) + " must be a number from 0 to 10000 (exclusive of 0)");
  }
}

}  // namespace

Sequence load_wave(const std::string& path, double csv_fps) {
  const std::string text = io::read_file(path);
  Sequence s;
  s.kind = "wave";
  s.fps = csv_fps;
  const std::string_view body = trim(text);
  if (extension(path) == ".json" || (!body.empty() && body.front() == '{')) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      throw IoError(path, json_error_line(text, e.byte),
                    "invalid JSON (expected {\"fps\": F, \"values\": [...]})");
    } catch (const nlohmann::json::exception& e) {  // e.g. a number too large for a double
      throw IoError(path, 0, std::string("invalid JSON: ") + e.what());
    }
    if (!j.is_object())
      throw IoError(path, 0, "expected a JSON object {\"fps\": F, \"values\": [...]}");
    if (j.contains("fps")) {
      if (!j["fps"].is_number()) throw IoError(path, 0, "field 'fps' must be a number");
      s.fps = j["fps"].get<double>();
      check_fps(path, s.fps, "field 'fps'");
    }
    if (!j.contains("values") || !j["values"].is_array())
      throw IoError(path, 0, "field 'values' must be an array of numbers");
    const auto& v = j["values"];
    if (v.empty()) throw IoError(path, 0, "field 'values' is empty");
    if (static_cast<long long>(v.size()) > kMaxControlFrames) {
      throw IoError(path, 0,
                    "field 'values' has more than " + std::to_string(kMaxControlFrames) +
                        " entries (the control limit)");
    }
    s.values.resize(static_cast<Eigen::Index>(v.size()), 1);
    for (size_t i = 0; i < v.size(); ++i) {
      // Entries are counted from 1, like the values of CSV rows.
      if (!v[i].is_number())
        throw IoError(path, 0,
                      "field 'values' entry " + std::to_string(i + 1) + " is not a number");
      s.values(static_cast<Eigen::Index>(i), 0) = v[i].get<double>();
      if (!std::isfinite(s.values(static_cast<Eigen::Index>(i), 0))) {
        throw IoError(path, 0, "field 'values' entry " + std::to_string(i + 1) + " is not finite");
      }
    }
    return s;
  }
  check_fps(path, csv_fps, "the control rate (control_fps)");
  s.values = read_numeric_rows(path, text);
  if (s.values.cols() != 1) {
    throw IoError(path, 0,
                  "a waveform has one value per line, this file has " +
                      std::to_string(s.values.cols()) + " (read it as the control type matrix)");
  }
  return s;
}

Sequence load_labels(const std::string& path, double fps) {
  check_fps(path, fps, "the control rate (control_fps)");
  return parse_labels(io::read_file(path), path, fps);
}

Sequence parse_labels(const std::string& text, const std::string& path, double fps) {
  check_fps(path, fps, "the control rate (control_fps)");
  const std::vector<std::string_view> lines = split_lines(text);
  std::vector<int> frames;  // label index per frame
  std::vector<std::string> names;
  std::map<std::string, int> index;
  int line_no = 0;
  auto label_id = [&](const std::string& name) {
    const auto it = index.find(name);
    if (it != index.end()) return it->second;
    if (names.size() >= static_cast<size_t>(kMaxLabels)) {
      throw IoError(
          path, line_no,
          "more than " + std::to_string(kMaxLabels) + " distinct labels (the labels limit)");
    }
    names.push_back(name);
    return index[name] = static_cast<int>(names.size()) - 1;
  };
  // Segments ("walk:60") when any non-comment line holds a ':'; else one label per line.
  const bool segments = std::any_of(lines.begin(), lines.end(), [](std::string_view l) {
    return !skip_line(l) && l.find(':') != std::string_view::npos;
  });
  for (size_t li = 0; li < lines.size(); ++li) {
    if (skip_line(lines[li])) continue;
    line_no = static_cast<int>(li + 1);
    if (!segments) {
      const int id = label_id(std::string(trim(lines[li])));
      frames.push_back(id);
    } else {
      for (std::string_view tok : split_fields(lines[li])) {
        const size_t colon = tok.rfind(':');
        if (colon == std::string_view::npos || colon == 0) {
          throw IoError(
              path, line_no,
              "segment '" + std::string(tok) + "' is not LABEL:COUNT (e.g. walk:60 or jump:1.5s)");
        }
        std::string_view count = tok.substr(colon + 1);
        const bool secs = !count.empty() && count.back() == 's';
        if (secs) count.remove_suffix(1);
        double c = 0.0;
        if (!parse_number(count, c) || !std::isfinite(c) || c <= 0.0) {
          throw IoError(path, line_no,
                        "segment '" + std::string(tok) +
                            "': the count must be a positive number of frames, or seconds with an "
                            "'s' suffix");
        }
        const double n = secs ? std::round(c * fps) : c;
        if (!secs && n != std::floor(n)) {
          throw IoError(path, line_no,
                        "segment '" + std::string(tok) +
                            "': a frame count must be a whole number (add 's' for seconds)");
        }
        if (n < 1)
          throw IoError(path, line_no,
                        "segment '" + std::string(tok) + "' is shorter than one frame");
        if (static_cast<double>(frames.size()) + n > static_cast<double>(kMaxControlFrames)) {
          throw IoError(
              path, line_no,
              "more than " + std::to_string(kMaxControlFrames) + " frames (the control limit)");
        }
        const int id = label_id(std::string(tok.substr(0, colon)));
        frames.insert(frames.end(), static_cast<size_t>(n), id);
      }
    }
    if (static_cast<long long>(frames.size()) > kMaxControlFrames) {
      throw IoError(
          path, line_no,
          "more than " + std::to_string(kMaxControlFrames) + " frames (the control limit)");
    }
  }
  if (frames.empty())
    throw IoError(path, 0,
                  "no labels (expected segments like 'walk:60 jump:30' or one label per line)");
  // The one-hot matrix holds frames x labels doubles: bound it before allocating (400 MB).
  if (static_cast<double>(frames.size()) * static_cast<double>(names.size()) >
      static_cast<double>(kMaxLabelCells)) {
    throw IoError(path, 0,
                  std::to_string(frames.size()) + " frames x " + std::to_string(names.size()) +
                      " labels is more than the " + std::to_string(kMaxLabelCells) +
                      " one-hot cells allowed");
  }
  Sequence s;
  s.kind = "labels";
  s.fps = fps;
  s.labels = names;
  s.values = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(frames.size()),
                                   static_cast<Eigen::Index>(names.size()));
  for (size_t f = 0; f < frames.size(); ++f)
    s.values(static_cast<Eigen::Index>(f), frames[f]) = 1.0;
  return s;
}

Sequence load_matrix(const std::string& path, double fps) {
  check_fps(path, fps, "the control rate (control_fps)");
  Sequence s;
  s.kind = "matrix";
  s.fps = fps;
  s.values = read_numeric_rows(path, io::read_file(path));
  return s;
}

Sequence load_motion(const std::string& path) {
  Sequence s;
  const motion::Motion m = io::read_bvh(path, {}, &s.warnings);
  s.kind = "motion";
  s.fps = m.fps;
  s.values = motion::encode(m, motion::feature_layout(m));
  return s;
}

Kind parse_kind(const std::string& name) {
  if (name == "wave") return Kind::Wave;
  if (name == "labels") return Kind::Labels;
  if (name == "matrix") return Kind::Matrix;
  if (name == "motion") return Kind::Motion;
  if (name == "sketch") return Kind::Sketch;
  if (name == "audio") return Kind::Audio;
  throw std::invalid_argument("unknown control type '" + name +
                              "' (expected wave, labels, matrix, motion, sketch or audio)");
}

const char* to_string(Kind kind) {
  switch (kind) {
    case Kind::Wave:
      return "wave";
    case Kind::Labels:
      return "labels";
    case Kind::Matrix:
      return "matrix";
    case Kind::Motion:
      return "motion";
    case Kind::Sketch:
      return "sketch";
    case Kind::Audio:
      return "audio";
  }
  return "?";
}

Kind infer_kind(const std::string& path) {
  const std::string e = extension(path);
  if (e == ".bvh") return Kind::Motion;
  if (e == ".txt" || e == ".labels") return Kind::Labels;
  if (e == ".svg") return Kind::Sketch;
  if (e == ".wav" || e == ".flac" || e == ".ogg" || e == ".oga") return Kind::Audio;
  if (e == ".json") {
    std::string text;
    try {
      text = io::read_file(path);
    } catch (const IoError&) {
      return Kind::Wave;  // unreadable: the loader reports it with the path
    }
    return text.find("\"points\"") != std::string::npos ||
                   text.find("\"strokes\"") != std::string::npos
               ? Kind::Sketch
               : Kind::Wave;
  }
  if (e == ".csv" || e == ".tsv") {
    const std::string text = io::read_file(path);
    for (std::string_view line : split_lines(text)) {
      if (skip_line(line)) continue;
      double v = 0.0;
      const auto f = split_fields(line);
      if (f.size() == 1 && parse_number(f[0], v)) return Kind::Wave;
      if (f.size() > 1) return Kind::Matrix;
    }
    return Kind::Wave;
  }
  throw IoError(path, 0,
                "cannot tell the control type from the extension '" + e +
                    "' (give the control type: wave, labels, matrix, motion, sketch or audio)");
}

Sequence load_for_alignment(const std::string& path, Kind kind, const LoadOptions& o, double fps,
                            std::optional<double> seconds) {
  Sequence y = load(path, kind, o);
  y.source_fps = y.fps;
  y = resample(y, fps);
  if (seconds) y = stretch(y, std::max(1, static_cast<int>(std::lround(*seconds * fps))));
  return y;
}

namespace {

// The frames of `y` whose times i / fps fall in [o.start, o.end).
Sequence crop(Sequence y, const std::string& path, const LoadOptions& o) {
  if (o.start == 0.0 && std::isinf(o.end)) return y;
  const double eps = 1e-9;
  const long long f0 = static_cast<long long>(std::ceil(o.start * y.fps - eps));
  const long long f1 =
      std::isinf(o.end)
          ? y.frames()
          : std::min<long long>(y.frames(), static_cast<long long>(std::ceil(o.end * y.fps - eps)));
  if (f0 >= y.frames() || f1 <= f0) {
    std::ostringstream m;
    m << "the range from " << o.start << " s starts at or after the end of the control ("
      << y.frames() / y.fps << " s)";
    throw IoError(path, 0, m.str());
  }
  y.values = y.values.middleRows(f0, f1 - f0).eval();
  return y;
}

Sequence load_whole(const std::string& path, Kind kind, const LoadOptions& o) {
  switch (kind) {
    case Kind::Wave:
      return load_wave(path, o.fps);
    case Kind::Labels:
      return load_labels(path, o.fps);
    case Kind::Matrix:
      return load_matrix(path, o.fps);
    case Kind::Motion:
      return load_motion(path);
    case Kind::Sketch: {
      SketchOptions so;
      so.fps = o.sketch_fps;
      so.point_rate = o.fps;
      so.sigma = o.sketch_sigma;
      return load_sketch(path, so);
    }
    case Kind::Audio:
      return load_audio(path, o.audio_fps, o.audio_standardize, o.start, o.end);
  }
  throw std::invalid_argument("unknown control kind");
}

}  // namespace

Sequence load(const std::string& path, Kind kind, const LoadOptions& o) {
  if (!(o.start >= 0.0) || !(o.end > o.start)) {
    throw std::invalid_argument("control range: expected 0 <= start < end seconds");
  }
  Sequence y = load_whole(path, kind, o);
  return kind == Kind::Audio ? y : crop(std::move(y), path, o);  // audio decodes only the range
}

}  // namespace mamm::control
