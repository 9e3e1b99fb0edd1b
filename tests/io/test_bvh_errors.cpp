// Library-level error behaviour of the BVH reader. The exact texts of each malformed case are
// asserted through the CLI in tests/cli; here: limits, and that no mutation of a real file can make
// the reader crash, hang or throw anything but IoError.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {
const char* kSmall =
    "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
    "Yrotation Xrotation\n"
    " JOINT c\n {\n  OFFSET 1 0 0\n  CHANNELS 3 Zrotation Yrotation Xrotation\n  End Site\n  {\n   "
    "OFFSET 0 2 0\n  }\n }\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3 90 0 0 0 0 90\n1 2 3 90 0 0 0 0 90\n";

std::string error_of(const std::string& text, const io::BvhLimits& limits = {}) {
  try {
    io::parse_bvh(text, "t.bvh", limits);
  } catch (const io::IoError& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(BvhErrors, ErrorNamesFileAndLine) {
  std::string text = kSmall;
  text.replace(text.find("0 0 90\n1"), 6, "0 x 90");
  try {
    io::parse_bvh(text, "bad.bvh");
    FAIL();
  } catch (const io::IoError& e) {
    EXPECT_EQ(e.file(), "bad.bvh");
    EXPECT_EQ(e.line(), 19);
    EXPECT_STREQ(e.what(), "bad.bvh:19: value 8 of frame 1 ('x') is not a number");
  }
}

TEST(BvhErrors, JointAndFrameLimits) {
  io::BvhLimits limits;
  limits.max_joints = 1;
  EXPECT_EQ(error_of(kSmall, limits), "t.bvh:6: more than 1 joints (the reader's limit)");
  limits = {};
  limits.max_frames = 1;
  EXPECT_EQ(
      error_of(kSmall, limits),
      "t.bvh:17: 'Frames: 2' is too large to be real (the rest of the file has room for at most 4 "
      "frame lines, the reader's limit is 1)");
}

// Fuzz finding 8 (docs/robustness.md): a Frame Time of 8.3e305 s was read, and format_bvh then
// wrote a file parse_bvh refused. The reader takes kMinFrameTime to kMaxFrameTime, both ends
// included.
TEST(BvhErrors, FrameTimeOutsideTheSupportedRange) {
  auto with_frame_time = [](const std::string& t) {
    std::string text = kSmall;
    text.replace(text.find("Frame Time: 0.1"), 15, "Frame Time: " + t);
    return text;
  };
  const std::string range =
      "' is outside the supported 0.000001 to 3600 s per frame (1000000 fps to one frame an hour)";
  EXPECT_EQ(error_of(with_frame_time("0.00833331e308")),
            "t.bvh:18: 'Frame Time: 0.00833331e308" + range);
  EXPECT_EQ(error_of(with_frame_time("3600.0000001")),
            "t.bvh:18: 'Frame Time: 3600.0000001" + range);
  EXPECT_EQ(error_of(with_frame_time("9.99e-7")), "t.bvh:18: 'Frame Time: 9.99e-7" + range);
  EXPECT_EQ(error_of(with_frame_time("1e-320")),
            "t.bvh:18: 'Frame Time: 1e-320" + range);  // subnormal
  EXPECT_EQ(error_of(with_frame_time("0")), "t.bvh:18: 'Frame Time: 0' must be positive");
  EXPECT_EQ(error_of(with_frame_time("1e-6")), "(no error)");
  EXPECT_EQ(error_of(with_frame_time("3600")), "(no error)");
  // The finding itself, with its CR line endings and bytes over 0x7f in the joint names.
  const std::string finding = io::read_file(
      (test::repo_data().parent_path() / "fuzz/regressions/bvh/huge_frame_time.bvh").string());
  EXPECT_EQ(error_of(finding), "t.bvh:23: 'Frame Time: 0.00833331e308" + range);
}

TEST(BvhErrors, DuplicateChannelsAndMissingFrameLinesAreErrors) {
  std::string dup = kSmall;
  dup.replace(dup.find("Zrotation Yrotation Xrotation\n JOINT"), 9, "Xrotation");
  EXPECT_EQ(error_of(dup), "t.bvh:5: channel Xrotation listed twice for joint 'r'");
  std::string fewer = kSmall;
  fewer.replace(fewer.find("Frames: 2"), 9, "Frames: 3");
  EXPECT_EQ(error_of(fewer), "t.bvh:20: file ends after 2 frame lines, but 'Frames:' declares 3");
  EXPECT_EQ(error_of(std::string(kSmall) + "\n\n  \n"),
            "(no error)");  // trailing blank lines are fine
}

// More frame lines than 'Frames:' declares: the declared count is read, as three.js' BVHLoader
// reads it, and one warning names the first line left out (whatever the extra lines hold).
TEST(BvhErrors, ExtraFrameLinesAreIgnoredWithAWarning) {
  std::vector<std::string> warnings;
  const motion::Motion m = io::parse_bvh(std::string(kSmall) + "\n5 5 5 0 0 0 0 0 0\nnot a frame\n",
                                         "t.bvh", {}, &warnings);
  EXPECT_EQ(m.frames(), 2);
  EXPECT_DOUBLE_EQ(m.translations(1, 0), 1.0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0],
            "t.bvh:22: 2 more frame lines than 'Frames: 2' declares, from this line on; read the "
            "first 2 frames, as three.js' BVHLoader does");
  warnings.clear();
  io::parse_bvh(std::string(kSmall) + "1 2 3 90 0 0 0 0 90\n", "t.bvh", {}, &warnings);
  EXPECT_EQ(warnings, std::vector<std::string>{
                          "t.bvh:21: 1 more frame line than 'Frames: 2' declares, from this line "
                          "on; read the first 2 frames, as three.js' BVHLoader does"});
  warnings.clear();
  io::parse_bvh(kSmall, "t.bvh", {}, &warnings);
  EXPECT_TRUE(warnings.empty());
  // Without a warnings vector the file still reads.
  EXPECT_EQ(error_of(std::string(kSmall) + "1 2 3 90 0 0 0 0 90\n"), "(no error)");
}

TEST(BvhErrors, TruncatedAndMutatedRealFilesNeverCrash) {
  const std::string text = io::read_file((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  std::mt19937 rng(1234);
  int errors = 0;
  // Truncations at many points, including inside the hierarchy and mid-number.
  for (size_t cut = 0; cut < text.size(); cut += 997) {
    const std::string e = error_of(text.substr(0, cut));
    if (e != "(no error)") ++errors;
  }
  // Random byte replacements with characters that matter to the grammar.
  const std::string alphabet = "{}\n\r\t -+.eE0123456789xMOTIONFrames:";
  for (int k = 0; k < 300; ++k) {
    std::string t = text.substr(0, 12000);
    for (int m = 0; m < 4; ++m) {
      t[std::uniform_int_distribution<size_t>(0, t.size() - 1)(rng)] =
          alphabet[std::uniform_int_distribution<size_t>(0, alphabet.size() - 1)(rng)];
    }
    const std::string e = error_of(t);
    if (e != "(no error)") ++errors;
  }
  EXPECT_GT(errors, 300);  // almost every mutation is caught, and none crashed
}

TEST(BvhErrors, BraceInAJointNameIsRefused) {
  // Found by fuzzing: "ROOT Hips{ {" was read as a joint named "Hips{", which the writer then
  // wrote back as an unreadable file.
  std::string text = kSmall;
  text.replace(text.find("ROOT r\n{"), 8, "ROOT r{ {");
  EXPECT_EQ(error_of(text),
            "t.bvh:2: ROOT name 'r{' contains a brace (expected the name, then '{')");
  std::string ok = kSmall;
  ok.replace(ok.find("ROOT r\n{"), 8, "ROOT r {");
  EXPECT_EQ(error_of(ok), "(no error)");
}

// Frame lines are read by chunks of 64 frames on several threads (parse_bvh's `threads`): the
// motion is the same as on one, and the error is still the file's first (a bad value in frame 100
// is reported, not the one in frame 300 that another thread may reach first, and not the missing
// frame lines at the end).
TEST(BvhErrors, ThreadedFrameLinesGiveTheSameMotionAndTheFirstError) {
  const auto path = test::shared_data() / "motion/cmu_mb/01_01.bvh";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "../shared/data not present";
  const std::string text = io::read_file(path.string());
  const motion::Motion one = io::parse_bvh(text, "01_01.bvh", {}, nullptr, 1);
  const motion::Motion two = io::parse_bvh(text, "01_01.bvh", {}, nullptr, 2);
  ASSERT_GT(one.frames(), 1000);
  EXPECT_EQ(one.translations, two.translations);
  ASSERT_EQ(one.rotations.size(), two.rotations.size());
  for (size_t i = 0; i < one.rotations.size(); ++i)
    ASSERT_EQ(one.rotations[i].coeffs(), two.rotations[i].coeffs()) << i;

  // The frame lines' starts, to spoil frames 100 and 300 and drop the last.
  const size_t motion_at = text.find("Frame Time:");
  std::vector<size_t> starts;
  for (size_t p = text.find('\n', motion_at) + 1; p < text.size(); p = text.find('\n', p) + 1) {
    starts.push_back(p);
    if (text.find('\n', p) == std::string::npos) break;
  }
  ASSERT_GT(starts.size(), 400u);
  std::string bad = text;
  for (const size_t frame : {300u, 100u}) bad[starts[frame - 1]] = 'x';
  bad.resize(starts.back());  // the last frame line gone: the file also ends early
  for (const int threads : {1, 2, 4}) {
    SCOPED_TRACE(threads);
    try {
      io::parse_bvh(bad, "bad.bvh", {}, nullptr, threads);
      FAIL() << "no error";
    } catch (const io::IoError& e) {
      EXPECT_NE(std::string(e.what()).find("value 1 of frame 100 ("), std::string::npos)
          << e.what();
    }
  }
  bad = text;
  bad.resize(starts.back());
  for (const int threads : {1, 2}) {
    EXPECT_NE(error_of(bad).find("file ends after"), std::string::npos);
    try {
      io::parse_bvh(bad, "bad.bvh", {}, nullptr, threads);
      FAIL() << "no error";
    } catch (const io::IoError& e) {
      EXPECT_NE(std::string(e.what()).find("file ends after"), std::string::npos) << e.what();
    }
  }
}
