// Shared helpers of the libFuzzer targets: the one rule every parser must keep (succeed, or throw
// the project's error type) and a per-process scratch file for loaders that take a path.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <string_view>
#include <typeinfo>

#include "mamm/io/error.hpp"

namespace mamm::fuzz {

/// Reports a broken rule and aborts, so libFuzzer saves the input as a crash artifact.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "mamm fuzz: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// What a target accepts besides success and io::IoError.
enum class Allow { IoErrorOnly, IoErrorOrInvalidArgument };

/// Runs `f`; io::IoError (and std::invalid_argument when allowed) is a correct answer to bad input,
/// any other exception escaping is a bug. Returns true when `f` succeeded.
template <class F>
bool expect_success_or_io_error(F&& f, Allow allow = Allow::IoErrorOnly) {
  try {
    f();
    return true;
  } catch (const io::IoError& e) {
    if (std::string_view(e.what()).empty()) fail("io::IoError with an empty message");
    return false;
  } catch (const std::invalid_argument& e) {
    if (allow != Allow::IoErrorOrInvalidArgument)
      fail(std::string("std::invalid_argument escaped: ") + e.what());
    return false;
  } catch (const std::exception& e) {
    fail(std::string("unexpected exception ") + typeid(e).name() + " escaped: " + e.what());
  } catch (...) {
    fail("a non-std exception escaped");
  }
}

/// A file under /dev/shm (tmpfs; /tmp when absent) named mamm-fuzz-TARGET-PID.EXT, rewritten with
/// each input and removed at exit, for the loaders that only take a path.
class ScratchFile {
 public:
  ScratchFile(const char* target, const char* ext) {
    const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    path_ = std::string(dir) + "/mamm-fuzz-" + target + "-" + std::to_string(::getpid()) + ext;
  }
  ~ScratchFile() { ::unlink(path_.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  /// Replaces the file's content with data[0, size) and returns its path.
  const std::string& write(const uint8_t* data, size_t size) {
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) fail("cannot create the scratch file " + path_);
    size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd, data + done, size - done);
      if (n <= 0) fail("cannot write the scratch file " + path_);
      done += static_cast<size_t>(n);
    }
    ::close(fd);
    return path_;
  }

 private:
  std::string path_;
};

}  // namespace mamm::fuzz
