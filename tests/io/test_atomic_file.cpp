#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"

namespace fs = std::filesystem;

TEST(AtomicFile, ReplacesContentAndLeavesNoTemporary) {
  const fs::path dir = fs::temp_directory_path() / ("mamm-atomic-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / "out.txt";
  mamm::io::write_file_atomically(out.string(), "first");
  mamm::io::write_file_atomically(out.string(), "second");
  EXPECT_EQ(mamm::io::read_file(out.string()), "second");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}

TEST(AtomicFile, FailureLeavesThePreviousFile) {
  const fs::path dir = fs::temp_directory_path() / ("mamm-atomic2-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / "out.txt";
  mamm::io::write_file_atomically(out.string(), "keep me");
  // A directory in the way of the rename: the write must fail and change nothing.
  const fs::path blocked = dir / "sub";
  fs::create_directories(blocked / "x");
  EXPECT_THROW(mamm::io::write_file_atomically(blocked.string(), "new"), mamm::io::IoError);
  EXPECT_EQ(mamm::io::read_file(out.string()), "keep me");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2);  // out.txt and sub/, no temporary left
  // A missing folder is a clear error naming the path.
  try {
    mamm::io::write_file_atomically((dir / "no/such/dir/f.bvh").string(), "x");
    FAIL() << "expected IoError";
  } catch (const mamm::io::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/dir/f.bvh: cannot create a temporary file"),
              std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(AtomicFile, ReadingADirectoryOrMissingFileIsAnError) {
  EXPECT_THROW(mamm::io::read_file("/nonexistent/file.bvh"), mamm::io::IoError);
  EXPECT_THROW(mamm::io::read_file(fs::temp_directory_path().string()), mamm::io::IoError);
}
