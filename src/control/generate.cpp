#include "mamm/control/generate.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace mamm::control {

WaveShape parse_wave_shape(const std::string& name) {
  if (name == "sine") return WaveShape::Sine;
  if (name == "square") return WaveShape::Square;
  if (name == "triangle") return WaveShape::Triangle;
  throw std::invalid_argument("unknown wave shape '" + name +
                              "' (expected sine, square or triangle)");
}

std::string WaveSpec::validate() const {
  std::string msg;
  auto bad = [&](const std::string& m) { msg += (msg.empty() ? "" : "; ") + m; };
  if (frequencies.empty()) bad("give at least one frequency");
  for (double f : frequencies) {
    if (!(f > 0 && std::isfinite(f))) bad("frequencies must be > 0 Hz");
  }
  if (!(seconds > 0 && seconds <= 36000)) bad("seconds must be in (0, 36000]");
  if (!(fps > 0 && fps <= 10000)) bad("fps must be in (0, 10000]");
  if (!std::isfinite(amplitude)) bad("amplitude must be finite");
  if (!std::isfinite(center_alternate)) bad("center_alternate must be finite");
  if (!(center_period > 0 && std::isfinite(center_period))) bad("center_period must be > 0");
  return msg;
}

Sequence make_wave(const WaveSpec& spec) {
  if (const std::string m = spec.validate(); !m.empty()) throw std::invalid_argument(m);
  const int n = static_cast<int>(std::lround(spec.seconds * spec.fps)) + 1;
  Sequence s;
  s.kind = "wave";
  s.fps = spec.fps;
  s.values.resize(n, 1);
  const double part = spec.seconds / static_cast<double>(spec.frequencies.size());
  double phase = 0.0;  // in cycles
  for (int i = 0; i < n; ++i) {
    const double t = i / spec.fps;
    const size_t k = std::min(spec.frequencies.size() - 1, static_cast<size_t>(t / part));
    const double c = phase - std::floor(phase);
    double v = 0.0;
    switch (spec.shape) {
      case WaveShape::Sine:
        v = std::sin(2 * std::numbers::pi * c);
        break;
      case WaveShape::Square:
        v = c < 0.5 ? 1.0 : -1.0;
        break;
      case WaveShape::Triangle:
        v = c < 0.25 ? 4 * c : (c < 0.75 ? 2 - 4 * c : 4 * c - 4);
        break;
    }
    const double centre =
        spec.center_alternate == 0.0
            ? 0.0
            : (static_cast<long long>(std::floor(t / spec.center_period)) % 2 == 0 ? 1.0 : -1.0) *
                  spec.center_alternate;
    s.values(i, 0) = centre + spec.amplitude * v;
    phase += spec.frequencies[k] / spec.fps;
  }
  return s;
}

std::string wave_json(const Sequence& wave) {
  std::string out = "{\"fps\": ";
  char buf[32];
  auto num = [&](double v) {
    const auto r = std::to_chars(buf, buf + sizeof(buf), v);
    out.append(buf, r.ptr);
  };
  num(wave.fps);
  out += ", \"values\": [";
  for (Eigen::Index i = 0; i < wave.values.rows(); ++i) {
    if (i) out += ", ";
    num(wave.values(i, 0));
  }
  out += "]}\n";
  return out;
}

std::string labels_text(const Sequence& labels) {
  std::string out;
  Eigen::Index i = 0;
  const Eigen::Index n = labels.values.rows();
  while (i < n) {
    Eigen::Index id = 0;
    labels.values.row(i).maxCoeff(&id);
    Eigen::Index j = i;
    while (j < n && labels.values(j, id) == 1.0) ++j;
    const std::string name = id < static_cast<Eigen::Index>(labels.labels.size())
                                 ? labels.labels[id]
                                 : std::to_string(id);
    if (!out.empty()) out += ' ';
    out += name;
    out += ':';
    out += std::to_string(j - i);
    i = std::max(j, i + 1);
  }
  return out + "\n";
}

}  // namespace mamm::control
