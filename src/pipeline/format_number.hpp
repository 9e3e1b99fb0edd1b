// Numbers in the pipeline's messages: as a stream prints a double (6 significant digits).
#pragma once

#include <sstream>
#include <string>

namespace mamm::pipeline::detail {

inline std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace mamm::pipeline::detail
