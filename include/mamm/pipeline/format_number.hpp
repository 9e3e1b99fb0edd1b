// Numbers in messages, as every front end prints them.
#pragma once

#include <sstream>
#include <string>

namespace mamm::pipeline {

/// `v` as a stream prints a double (6 significant digits: "30", "0.133333", "1e+06").
inline std::string format_number(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace mamm::pipeline
