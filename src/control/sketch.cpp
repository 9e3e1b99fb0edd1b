#include "mamm/control/sketch.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mamm/control/load.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"

namespace mamm::control {
namespace {

using io::IoError;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr long long kMaxPoints = 1000000;  // sketch length limit (points over all strokes)

bool parse_double(std::string_view tok, double& v) {
  while (!tok.empty() && std::isspace(static_cast<unsigned char>(tok.front())))
    tok.remove_prefix(1);
  while (!tok.empty() && std::isspace(static_cast<unsigned char>(tok.back()))) tok.remove_suffix(1);
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && ptr == tok.data() + tok.size() && std::isfinite(v);
}

Stroke to_stroke(const std::vector<Eigen::Vector3d>& pts) {
  Stroke s(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) s.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
  return s;
}

// ---- JSON -------------------------------------------------------------------------------------

Stroke json_stroke(const std::string& path, const nlohmann::json& a, const std::string& field) {
  if (!a.is_array())
    throw IoError(path, 0, field + ": expected an array of [x, y] or [x, y, t] points");
  std::vector<Eigen::Vector3d> pts;
  for (size_t i = 0; i < a.size(); ++i) {
    const auto& p = a[i];
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (!p.is_array() || (p.size() != 2 && p.size() != 3))
      throw IoError(path, 0, f + ": expected [x, y] or [x, y, t]");
    Eigen::Vector3d v(kNaN, kNaN, kNaN);
    for (size_t c = 0; c < p.size(); ++c) {
      if (!p[c].is_number() || !std::isfinite(p[c].get<double>()))
        throw IoError(path, 0, f + ": expected finite numbers");
      v[static_cast<Eigen::Index>(c)] = p[c].get<double>();
    }
    pts.push_back(v);
  }
  return to_stroke(pts);
}

std::vector<Stroke> read_json(const std::string& path, const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw IoError(path, json_error_line(text, e.byte),
                  "invalid JSON (expected {\"points\": [[x, y, t], ...]})");
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path, 0, std::string("invalid JSON: ") + e.what());
  }
  if (!j.is_object())
    throw IoError(path, 0,
                  "expected a JSON object {\"points\": [...]} or {\"strokes\": [[...], ...]}");
  std::vector<Stroke> strokes;
  if (j.contains("points")) {
    strokes.push_back(json_stroke(path, j["points"], "points"));
  } else if (j.contains("strokes")) {
    if (!j["strokes"].is_array()) throw IoError(path, 0, "strokes: expected an array of strokes");
    for (size_t s = 0; s < j["strokes"].size(); ++s) {
      strokes.push_back(json_stroke(path, j["strokes"][s], "strokes[" + std::to_string(s) + "]"));
    }
  } else {
    throw IoError(path, 0, "expected a field \"points\" or \"strokes\"");
  }
  return strokes;
}

// ---- CSV --------------------------------------------------------------------------------------

std::vector<Stroke> read_csv(const std::string& path, const std::string& text) {
  std::vector<Stroke> strokes;
  std::vector<Eigen::Vector3d> cur;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  size_t width = 0;
  bool seen_data = false;
  auto flush = [&] {
    if (!cur.empty()) strokes.push_back(to_stroke(cur));
    cur.clear();
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos) {  // blank line: pen lift
      flush();
      continue;
    }
    if (line[first] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) fields.push_back(f);
    if (!seen_data && std::isalpha(static_cast<unsigned char>(line[first]))) {  // header "x,y,t"
      seen_data = true;
      continue;
    }
    seen_data = true;
    if (fields.size() != 2 && fields.size() != 3) {
      throw IoError(path, line_no,
                    "expected x,y or x,y,t, found " + std::to_string(fields.size()) + " values");
    }
    if (width == 0) width = fields.size();
    if (fields.size() != width) {
      throw IoError(path, line_no,
                    "expected " + std::to_string(width) + " values (as on the first row), found " +
                        std::to_string(fields.size()));
    }
    Eigen::Vector3d v(kNaN, kNaN, kNaN);
    for (size_t c = 0; c < fields.size(); ++c) {
      if (!parse_double(fields[c], v[static_cast<Eigen::Index>(c)])) {
        throw IoError(
            path, line_no,
            "value " + std::to_string(c + 1) + " ('" + fields[c] + "') is not a finite number");
      }
    }
    cur.push_back(v);
  }
  flush();
  return strokes;
}

// ---- SVG --------------------------------------------------------------------------------------

// The value of attribute `name` in the first element `tag`, or npos-empty if absent.
bool svg_attribute(const std::string& text, const std::string& tag, const std::string& name,
                   std::string& value, size_t& element_pos) {
  size_t pos = 0;
  while ((pos = text.find("<" + tag, pos)) != std::string::npos) {
    const char after = pos + tag.size() + 1 < text.size() ? text[pos + tag.size() + 1] : '\0';
    if (std::isspace(static_cast<unsigned char>(after)) || after == '/' || after == '>') break;
    pos += tag.size() + 1;
  }
  if (pos == std::string::npos) return false;
  element_pos = pos;
  const size_t end = text.find('>', pos);
  const std::string element =
      text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
  size_t a = 0;
  while ((a = element.find(name, a)) != std::string::npos) {
    const bool boundary = a > 0 && std::isspace(static_cast<unsigned char>(element[a - 1]));
    size_t e = a + name.size();
    while (e < element.size() && std::isspace(static_cast<unsigned char>(element[e]))) ++e;
    if (boundary && e < element.size() && element[e] == '=') {
      ++e;
      while (e < element.size() && std::isspace(static_cast<unsigned char>(element[e]))) ++e;
      if (e < element.size() && (element[e] == '"' || element[e] == '\'')) {
        const char q = element[e];
        const size_t close = element.find(q, e + 1);
        if (close == std::string::npos) return false;
        value = element.substr(e + 1, close - e - 1);
        return true;
      }
    }
    a += name.size();
  }
  return false;
}

int line_of(const std::string& text, size_t pos) {
  return 1 + static_cast<int>(std::count(
                 text.begin(), text.begin() + static_cast<long>(std::min(pos, text.size())), '\n'));
}

// Tokeniser for path data and point lists: numbers (with exponents, signs, "1.5.5" = 1.5 .5) and
// command letters.
class PathLexer {
 public:
  explicit PathLexer(const std::string& d) : d_(d) {}
  void skip() {
    while (i_ < d_.size() && (std::isspace(static_cast<unsigned char>(d_[i_])) || d_[i_] == ','))
      ++i_;
  }
  bool at_end() {
    skip();
    return i_ >= d_.size();
  }
  bool at_number() {
    skip();
    return i_ < d_.size() && (std::isdigit(static_cast<unsigned char>(d_[i_])) || d_[i_] == '-' ||
                              d_[i_] == '+' || d_[i_] == '.');
  }
  char command() {
    skip();
    return d_[i_++];
  }
  size_t pos() const { return i_; }
  bool number(double& v) {
    skip();
    const size_t s = i_;
    if (i_ < d_.size() && (d_[i_] == '-' || d_[i_] == '+')) ++i_;
    bool dot = false;
    while (i_ < d_.size() &&
           (std::isdigit(static_cast<unsigned char>(d_[i_])) || (!dot && d_[i_] == '.'))) {
      dot = dot || d_[i_] == '.';
      ++i_;
    }
    if (i_ < d_.size() && (d_[i_] == 'e' || d_[i_] == 'E')) {
      size_t e = i_ + 1;
      if (e < d_.size() && (d_[e] == '-' || d_[e] == '+')) ++e;
      if (e < d_.size() && std::isdigit(static_cast<unsigned char>(d_[e]))) {
        i_ = e;
        while (i_ < d_.size() && std::isdigit(static_cast<unsigned char>(d_[i_]))) ++i_;
      }
    }
    return parse_double(std::string_view(d_).substr(s, i_ - s), v);
  }

 private:
  const std::string& d_;
  size_t i_ = 0;
};

std::vector<Stroke> read_svg(const std::string& path, const std::string& text) {
  std::string d;
  size_t at = 0;
  const bool has_path = svg_attribute(text, "path", "d", d, at);
  std::string pts;
  size_t at_poly = 0;
  const bool has_poly = svg_attribute(text, "polyline", "points", pts, at_poly);
  std::vector<Stroke> strokes;
  std::vector<Eigen::Vector3d> cur;
  auto flush = [&] {
    if (cur.size() > 0) strokes.push_back(to_stroke(cur));
    cur.clear();
  };
  auto add = [&](double x, double y) {
    if (static_cast<long long>(cur.size()) >= kMaxPoints)
      throw IoError(path, 0, "more than 1000000 points (the sketch limit)");
    cur.emplace_back(x, y, kNaN);
  };
  if (has_poly && (!has_path || at_poly < at)) {
    PathLexer lx(pts);
    while (!lx.at_end()) {
      double x = 0, y = 0;
      if (!lx.number(x) || !lx.number(y)) {
        throw IoError(path, line_of(text, at_poly),
                      "polyline points: expected pairs of numbers (at character " +
                          std::to_string(lx.pos()) + ")");
      }
      add(x, y);
    }
    flush();
    return strokes;
  }
  if (!has_path) throw IoError(path, 0, "no <path d=\"...\"> or <polyline points=\"...\"> element");
  const int line = line_of(text, at);
  PathLexer lx(d);
  double x = 0, y = 0, sx = 0, sy = 0;
  char cmd = 0;
  auto need = [&](double& v) {
    if (!lx.number(v)) {
      throw IoError(path, line,
                    std::string("path d: command '") + cmd + "' expects a number at character " +
                        std::to_string(lx.pos()));
    }
  };
  while (!lx.at_end()) {
    if (!lx.at_number()) {
      cmd = lx.command();
      if (std::string("MmLlHhVvCcQqZz").find(cmd) == std::string::npos) {
        throw IoError(path, line,
                      std::string("path d: unsupported command '") + cmd + "' at character " +
                          std::to_string(lx.pos() - 1) + " (supported: M L H V C Q Z)");
      }
    } else if (cmd == 0) {
      throw IoError(path, line, "path d: must start with a command (M)");
    }
    const bool rel = std::islower(static_cast<unsigned char>(cmd));
    const double ox = rel ? x : 0, oy = rel ? y : 0;
    switch (std::toupper(static_cast<unsigned char>(cmd))) {
      case 'M': {
        double a = 0, b = 0;
        need(a);
        need(b);
        flush();
        x = ox + a;
        y = oy + b;
        sx = x;
        sy = y;
        add(x, y);
        cmd = rel ? 'l' : 'L';  // further pairs are line-tos
        break;
      }
      case 'L': {
        double a = 0, b = 0;
        need(a);
        need(b);
        x = ox + a;
        y = oy + b;
        add(x, y);
        break;
      }
      case 'H': {
        double a = 0;
        need(a);
        x = ox + a;
        add(x, y);
        break;
      }
      case 'V': {
        double b = 0;
        need(b);
        y = oy + b;
        add(x, y);
        break;
      }
      case 'C':
      case 'Q': {
        const bool cubic = std::toupper(static_cast<unsigned char>(cmd)) == 'C';
        double c[6];
        for (int k = 0; k < (cubic ? 6 : 4); ++k) need(c[k]);
        for (int k = 0; k < (cubic ? 6 : 4); k += 2) {
          c[k] += ox;
          c[k + 1] += oy;
        }
        for (int s = 1; s <= 16; ++s) {
          const double t = s / 16.0, u = 1 - t;
          if (cubic) {
            add(u * u * u * x + 3 * u * u * t * c[0] + 3 * u * t * t * c[2] + t * t * t * c[4],
                u * u * u * y + 3 * u * u * t * c[1] + 3 * u * t * t * c[3] + t * t * t * c[5]);
          } else {
            add(u * u * x + 2 * u * t * c[0] + t * t * c[2],
                u * u * y + 2 * u * t * c[1] + t * t * c[3]);
          }
        }
        x = cubic ? c[4] : c[2];
        y = cubic ? c[5] : c[3];
        break;
      }
      case 'Z':
        x = sx;
        y = sy;
        add(x, y);
        cmd = 0;
        break;
    }
  }
  flush();
  return strokes;
}

// Gaussian smoothing along rows, sigma in rows, edges repeat the end rows.
Eigen::MatrixXd smooth(const Eigen::MatrixXd& v, double sigma) {
  if (sigma <= 0.0 || v.rows() < 2) return v;
  const int r = static_cast<int>(std::ceil(4 * sigma));
  std::vector<double> w(2 * r + 1);
  double sum = 0;
  for (int k = -r; k <= r; ++k) sum += w[k + r] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (double& x : w) x /= sum;
  const int n = static_cast<int>(v.rows());
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, v.cols());
  for (int i = 0; i < n; ++i) {
    for (int k = -r; k <= r; ++k) out.row(i) += w[k + r] * v.row(std::clamp(i + k, 0, n - 1));
  }
  return out;
}

}  // namespace

std::string SketchOptions::validate() const {
  std::string msg;
  auto bad = [&](const std::string& m) { msg += (msg.empty() ? "" : "; ") + m; };
  if (!(fps > 0 && std::isfinite(fps))) bad("fps must be > 0");
  if (!(point_rate > 0 && std::isfinite(point_rate))) bad("point_rate must be > 0");
  if (!(svg_seconds > 0 && std::isfinite(svg_seconds))) bad("svg_seconds must be > 0");
  if (!(sigma >= 0 && std::isfinite(sigma))) bad("sigma must be >= 0");
  return msg;
}

std::vector<Stroke> read_sketch(const std::string& path) {
  const std::string text = io::read_file(path);
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const auto first = text.find_first_not_of(" \t\r\n");
  std::vector<Stroke> strokes;
  if (ext == ".svg" || (first != std::string::npos && text[first] == '<')) {
    strokes = read_svg(path, text);
  } else if (ext == "json" || (first != std::string::npos && text[first] == '{')) {
    strokes = read_json(path, text);
  } else {
    strokes = read_csv(path, text);
  }
  // Empty strokes carry nothing (a pen put down and lifted at once).
  strokes.erase(std::remove_if(strokes.begin(), strokes.end(),
                               [](const Stroke& st) { return st.rows() == 0; }),
                strokes.end());
  long long total = 0;
  for (const Stroke& s : strokes) total += s.rows();
  if (total == 0) throw IoError(path, 0, "no points");
  if (total > kMaxPoints) throw IoError(path, 0, "more than 1000000 points (the sketch limit)");
  // Timestamps: all or none, non-decreasing across strokes.
  const bool timed = !std::isnan(strokes.front()(0, 2));
  double last = -std::numeric_limits<double>::infinity();
  for (size_t s = 0; s < strokes.size(); ++s) {
    for (Eigen::Index i = 0; i < strokes[s].rows(); ++i) {
      const double t = strokes[s](i, 2);
      const std::string where =
          "stroke " + std::to_string(s + 1) + " point " + std::to_string(i + 1);
      if (std::isnan(t) == timed)
        throw IoError(path, 0, where + ": either every point has a time t or none does");
      if (timed && t < last) {
        throw IoError(path, 0,
                      where + ": time " + std::to_string(t) + " s goes back (previous " +
                          std::to_string(last) + " s)");
      }
      if (timed) last = t;
    }
  }
  return strokes;
}

Sequence sketch_to_sequence(const std::vector<Stroke>& strokes, const SketchOptions& opt,
                            bool arc_length_timing, const std::string& name) {
  if (const std::string m = opt.validate(); !m.empty()) throw std::invalid_argument("sketch: " + m);
  // One polyline with a time per point.
  std::vector<Eigen::Vector3d> pts;
  for (const Stroke& s : strokes) {
    for (Eigen::Index i = 0; i < s.rows(); ++i) pts.emplace_back(s(i, 0), s(i, 1), s(i, 2));
  }
  if (pts.empty()) throw IoError(name, 0, "no points");
  // Coordinates near the top of double's range (finite, but 1e308 - -1e308 is not) are first
  // divided by a power of two p that brings them below 2: exact, so the normalised curve is the
  // same as for reasonable units, and offset and scale are given back in the file's units.
  double largest = 0;
  for (const Eigen::Vector3d& q : pts)
    largest = std::max({largest, std::abs(q[0]), std::abs(q[1])});
  double prescale = 1.0;
  if (largest > 1e150) {
    prescale = std::ldexp(1.0, std::ilogb(largest));  // <= 2^1023, so largest / prescale < 2
    for (Eigen::Vector3d& q : pts) q.head<2>() /= prescale;
  }
  const bool timed = !std::isnan(pts.front()[2]);
  if (!timed) {
    if (arc_length_timing) {
      double total = 0;
      std::vector<double> cum(pts.size(), 0.0);
      for (size_t i = 1; i < pts.size(); ++i)
        cum[i] = total += (pts[i].head<2>() - pts[i - 1].head<2>()).norm();
      for (size_t i = 0; i < pts.size(); ++i)
        pts[i][2] =
            total > 0 ? opt.svg_seconds * cum[i] / total : static_cast<double>(i) / opt.point_rate;
    } else {
      for (size_t i = 0; i < pts.size(); ++i) pts[i][2] = static_cast<double>(i) / opt.point_rate;
    }
  }
  const double t0 = pts.front()[2];
  const double duration = pts.back()[2] - t0;
  const double span = std::floor(duration * opt.fps + 1e-6);  // checked before any cast
  if (!(span < static_cast<double>(kMaxControlFrames))) {
    throw IoError(name, 0, "the sketch lasts more than the control limit of 1000000 frames");
  }
  const int frames = static_cast<int>(span) + 1;
  Eigen::MatrixXd v(frames, 2);
  size_t seg = 0;
  for (int f = 0; f < frames; ++f) {
    const double t = t0 + f / opt.fps;
    while (seg + 1 < pts.size() && pts[seg + 1][2] <= t) ++seg;
    if (seg + 1 >= pts.size()) {
      v.row(f) = pts.back().head<2>().transpose();
      continue;
    }
    const double dt = pts[seg + 1][2] - pts[seg][2];
    const double w = dt > 0 ? (t - pts[seg][2]) / dt : 1.0;
    v.row(f) = ((1 - w) * pts[seg].head<2>() + w * pts[seg + 1].head<2>()).transpose();
  }
  Sequence s;
  s.kind = "sketch";
  s.fps = opt.fps;
  s.values = smooth(v, opt.sigma);
  s.offset = s.values.colwise().mean();
  const double radius = (s.values.rowwise() - s.offset).rowwise().norm().maxCoeff();
  s.scale = radius > 0 ? 1.0 / radius : 1.0;
  s.values = (s.values.rowwise() - s.offset) * s.scale;
  s.offset *= prescale;  // raw v maps to (v - offset) * scale
  s.scale /= prescale;
  return s;
}

Sequence load_sketch(const std::string& path, const SketchOptions& options) {
  const std::vector<Stroke> strokes = read_sketch(path);
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const bool svg = ext == ".svg" || io::read_file(path).find('<') < 8;
  return sketch_to_sequence(strokes, options, svg, path);
}

}  // namespace mamm::control
