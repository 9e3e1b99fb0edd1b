// The one exception type thrown at the io/ edge; the apps catch it and exit with status 1.
#pragma once

#include <stdexcept>
#include <string>

namespace mamm::io {

/// A bad or unreadable input file, or an output that could not be written. what() reads
/// "FILE:LINE: MESSAGE" (or "FILE: MESSAGE" when no line applies).
class IoError : public std::runtime_error {
 public:
  IoError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }  ///< 1-based; 0 when the error is not about one line

 private:
  std::string file_;
  int line_;
};

}  // namespace mamm::io
