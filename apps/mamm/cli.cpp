#include "cli.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

namespace mamm::cli {

Args::Args(const std::vector<std::string>& words, const std::vector<FlagSpec>& specs) {
  for (size_t i = 0; i < words.size(); ++i) {
    const std::string& w = words[i];
    if (w == "--help" || w == "-h") {
      help_ = true;
      continue;
    }
    if (w.size() > 1 && w[0] == '-' &&
        !(w.size() > 1 && (std::isdigit(static_cast<unsigned char>(w[1])) || w[1] == '.'))) {
      std::string name = w;
      std::optional<std::string> inline_value;
      if (const size_t eq = w.find('='); eq != std::string::npos) {
        name = w.substr(0, eq);
        inline_value = w.substr(eq + 1);
      }
      const FlagSpec* spec = nullptr;
      for (const FlagSpec& s : specs) {
        if (s.name == name) spec = &s;
      }
      if (!spec) throw UsageError("unknown option '" + name + "'");
      if (values_.count(name) && !spec->repeatable)
        throw UsageError("option '" + name + "' given twice");
      std::string value;
      if (spec->value.empty()) {
        if (inline_value) throw UsageError("option '" + name + "' takes no value");
      } else if (inline_value) {
        value = *inline_value;
      } else {
        if (i + 1 >= words.size())
          throw UsageError("option '" + name + "' needs a value (" + spec->value + ")");
        value = words[++i];
      }
      values_.emplace(name, value);  // the first value stays
      repeated_[name].push_back(value);
      continue;
    }
    positional_.push_back(w);
  }
}

std::optional<std::string> Args::get(const std::string& flag) const {
  const auto it = values_.find(flag);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> Args::all(const std::string& flag) const {
  const auto it = repeated_.find(flag);
  return it == repeated_.end() ? std::vector<std::string>{} : it->second;
}

std::optional<double> Args::number(const std::string& flag, double lo, double hi) const {
  const auto s = get(flag);
  if (!s) return std::nullopt;
  double v = 0.0;
  const char* b = s->data();
  const char* e = b + s->size();
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (s->empty() || ec != std::errc() || ptr != e || !std::isfinite(v)) {
    throw UsageError("option '" + flag + "' expects a number, got '" + *s + "'");
  }
  if (v < lo || v > hi) {
    std::ostringstream msg;
    msg << "option '" << flag << "' must be between " << lo << " and " << hi << ", got " << *s;
    throw UsageError(msg.str());
  }
  return v;
}

std::string format_flags(const std::vector<FlagSpec>& specs) {
  std::string out;
  for (const FlagSpec& s : specs) {
    std::string left = "  " + s.name + (s.value.empty() ? "" : " " + s.value);
    if (left.size() < 24)
      left.resize(24, ' ');
    else
      left += "  ";
    out += left + s.help + "\n";
  }
  out += "  -h, --help              show this help\n";
  return out;
}

}  // namespace mamm::cli
