#include "mamm/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "mamm/io/error.hpp"

namespace mamm::io {

IoError::IoError(std::string file, int line, const std::string& message)
    : std::runtime_error(line > 0 ? file + ":" + std::to_string(line) + ": " + message
                                  : file + ": " + message),
      file_(std::move(file)),
      line_(line) {}

void write_file_atomically(const std::string& path, std::string_view content) {
  std::vector<char> tmpl(path.begin(), path.end());
  const char suffix[] = ".tmp-XXXXXX";
  tmpl.insert(tmpl.end(), suffix, suffix + sizeof(suffix));  // includes the terminating NUL
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    throw IoError(path, 0,
                  std::string("cannot create a temporary file beside it: ") + std::strerror(errno));
  }
  const std::string tmp(tmpl.data());
  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw IoError(path, 0, std::string(what) + ": " + std::strerror(err));
  };
  const char* p = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write");
    }
    p += n;
    left -= static_cast<size_t>(n);
  }
  // mkstemp creates 0600; give the file the permissions an ordinary output would have.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  if (::fsync(fd) != 0) fail("cannot flush");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw IoError(path, 0, std::string("cannot close: ") + std::strerror(err));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw IoError(
        path, 0, std::string("cannot rename the temporary file into place: ") + std::strerror(err));
  }
}

std::string read_file(const std::string& path) {
  // One read() into a string of the file's size (and on to the end, should the file have grown
  // since), not a stream: an ostringstream fed from an ifstream's buffer grew by doubling and
  // copied, and reading a 1.5 MB BVH that way took longer than parsing it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IoError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0)
    throw IoError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw IoError(path, 0, "cannot open: not a regular file");
  std::string text(static_cast<size_t>(st.st_size) + 1, '\0');  // + 1: the end is seen at once
  size_t got = 0;
  for (;;) {
    if (got == text.size()) text.resize(2 * text.size());
    const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError(path, 0, std::string("cannot read: ") + std::strerror(errno));
    }
    if (n == 0) break;
    got += static_cast<size_t>(n);
  }
  text.resize(got);
  return text;
}

}  // namespace mamm::io
