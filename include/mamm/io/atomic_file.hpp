// Writing an output file so that a failure never leaves a half-written file behind.
#pragma once

#include <string>
#include <string_view>

namespace mamm::io {

/// Writes `content` to a temporary file beside `path`, flushes it to disk and renames it over
/// `path`. On any failure the temporary file is removed, `path` is left as it was, and IoError is
/// thrown naming `path`.
void write_file_atomically(const std::string& path, std::string_view content);

/// Reads a whole file; throws IoError naming the path when it cannot be opened or read.
std::string read_file(const std::string& path);

}  // namespace mamm::io
