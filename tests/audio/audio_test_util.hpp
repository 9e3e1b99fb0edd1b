// Helpers of the audio tests: a temporary folder, the what() of an io::IoError, WAV bytes written
// by hand (so headers can lie), running a command for its stdout, and matrix files.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mamm/io/error.hpp"

namespace mamm::test {

/// A fresh folder under the system temp dir, named after the running test, removed afterwards.
class AudioTempDir {
 public:
  AudioTempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("mamm_audio_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" +
            std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~AudioTempDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  AudioTempDir(const AudioTempDir&) = delete;
  AudioTempDir& operator=(const AudioTempDir&) = delete;

  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string p = path(name);
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  std::filesystem::path dir_;
};

/// The what() of the io::IoError that `f` throws, or "(no error)".
template <class F>
std::string audio_error_of(F&& f) {
  try {
    f();
  } catch (const io::IoError& e) {
    return e.what();
  }
  return "(no error)";
}

inline void put_le(std::string& s, uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

/// A 16-bit PCM RIFF/WAVE file: header fields as given (they may lie), then `pcm` (interleaved).
inline std::string wav_bytes(const std::vector<int16_t>& pcm, uint32_t rate, uint16_t channels,
                             int64_t data_size = -1) {
  const uint32_t data =
      static_cast<uint32_t>(data_size >= 0 ? data_size : static_cast<int64_t>(pcm.size() * 2));
  std::string s = "RIFF";
  put_le(s, 36ull + data, 4);
  s += "WAVEfmt ";
  put_le(s, 16, 4);
  put_le(s, 1, 2);  // PCM
  put_le(s, channels, 2);
  put_le(s, rate, 4);
  put_le(s, static_cast<uint64_t>(rate) * 2u * channels, 4);
  put_le(s, 2u * channels, 2);
  put_le(s, 16, 2);
  s += "data";
  put_le(s, data, 4);
  for (int16_t v : pcm) put_le(s, static_cast<uint16_t>(v), 2);
  return s;
}

/// Quotes `s` for /bin/sh.
inline std::string sh_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// The stdout of `command` (run by /bin/sh) and its exit status.
inline std::string run_capture(const std::string& command, int* status) {
  std::string out;
  FILE* p = ::popen(command.c_str(), "r");
  if (!p) {
    *status = -1;
    return out;
  }
  char buf[65536];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  *status = ::pclose(p);
  return out;
}

/// A CSV of numbers (one row per line, commas) as a matrix; an empty matrix when unreadable.
inline Eigen::MatrixXd read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<double> r;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) r.push_back(std::stod(cell));
    rows.push_back(r);
  }
  if (rows.empty()) return {};
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(rows[0].size()));
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() != rows[0].size()) return {};
    for (size_t j = 0; j < rows[i].size(); ++j)
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
  }
  return m;
}

/// Writes samples as raw little-endian float64 (the reference script's .f64 input).
inline void write_f64(const std::string& path, const std::vector<double>& x) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(x.data()),
            static_cast<std::streamsize>(x.size() * sizeof(double)));
}

}  // namespace mamm::test
