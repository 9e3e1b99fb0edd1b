// The documented input limits (docs/robustness.md): each is hit exactly, with its exact error text,
// and the largest accepted input still reads.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "mamm/control/audio.hpp"
#include "mamm/control/load.hpp"
#include "mamm/control/sketch.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"

namespace {

namespace fs = std::filesystem;
using mamm::io::IoError;

// The message of the IoError `f` throws ("" when it throws none, "other: ..." for another type).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("other: ") + e.what();
  }
  return "";
}

class Limits : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "mamm-limits-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name, const std::string& content) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  fs::path dir_;
};

// "v\n" repeated n times.
std::string lines(long long n, const std::string& v = "0") {
  std::string s;
  s.reserve(static_cast<size_t>(n) * (v.size() + 1));
  for (long long i = 0; i < n; ++i) s.append(v).push_back('\n');
  return s;
}

// ---- BVH: joints (BvhLimits::max_joints = 10000) and frames (max_frames = 10,000,000)
// -------------

// A ROOT with `children` flat JOINT siblings (5 lines each: the JOINT line is line 5k + 1) and one
// frame of 3 + children values.
std::string bvh_with_joints(int children) {
  std::string s =
      "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Xposition Yposition Zposition\n";
  for (int k = 1; k <= children; ++k)
    s += "JOINT J" + std::to_string(k) + "\n{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n}\n";
  s += "}\nMOTION\nFrames: 1\nFrame Time: 0.0333333\n0 0 0";
  for (int k = 0; k < children; ++k) s += " 0";
  return s + "\n";
}

TEST(BvhLimits, Defaults) {
  const mamm::io::BvhLimits d;
  EXPECT_EQ(d.max_joints, 10000);
  EXPECT_EQ(d.max_frames, 10000000);
}

TEST(BvhLimits, TenThousandJointsRead) {
  const mamm::motion::Motion m = mamm::io::parse_bvh(bvh_with_joints(9999), "joints.bvh");
  EXPECT_EQ(m.joints(), 10000);
}

TEST(BvhLimits, TenThousandAndOneJointsAreRefused) {
  // Joint 10001 is the 10000th JOINT, on line 5 * 10000 + 1.
  EXPECT_EQ(error_of([] { mamm::io::parse_bvh(bvh_with_joints(10000), "joints.bvh"); }),
            "joints.bvh:50001: more than 10000 joints (the reader's limit)");
}

std::string one_channel_bvh(long long frames_header, long long frame_lines) {
  return "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n}\nMOTION\nFrames: " +
         std::to_string(frames_header) + "\nFrame Time: 0.0333333\n" + lines(frame_lines);
}

TEST(BvhLimits, MoreThanTenMillionFramesAreRefusedBeforeReadingThem) {
  // The file really holds 10,000,001 frame lines (20 MB), so only the frame limit refuses it.
  // "Room" is the rest of the file after the Frames line (the Frame Time line included) / 2 bytes
  // per value + 1.
  EXPECT_EQ(
      error_of([] { mamm::io::parse_bvh(one_channel_bvh(10000001, 10000001), "frames.bvh"); }),
      "frames.bvh:8: 'Frames: 10000001' is too large to be real (the rest of the file has room for "
      "at "
      "most 10000013 frame lines, the reader's limit is 10000000)");
}

TEST(BvhLimits, FrameLimitIsExactAndConfigurable) {
  mamm::io::BvhLimits small;
  small.max_frames = 100;
  EXPECT_EQ(mamm::io::parse_bvh(one_channel_bvh(100, 100), "f.bvh", small).frames(), 100);
  EXPECT_EQ(error_of([&] { mamm::io::parse_bvh(one_channel_bvh(101, 101), "f.bvh", small); }),
            "f.bvh:8: 'Frames: 101' is too large to be real (the rest of the file has room for at "
            "most 113 frame "
            "lines, the reader's limit is 100)");
  small.max_joints = 3;
  EXPECT_EQ(mamm::io::parse_bvh(bvh_with_joints(2), "j.bvh", small).joints(), 3);
  EXPECT_EQ(error_of([&] { mamm::io::parse_bvh(bvh_with_joints(3), "j.bvh", small); }),
            "j.bvh:16: more than 3 joints (the reader's limit)");
}

TEST(BvhLimits, AHeaderCannotClaimMoreFramesThanTheFileHolds) {
  EXPECT_EQ(error_of([] { mamm::io::parse_bvh(one_channel_bvh(5000000, 3), "claim.bvh"); }),
            "claim.bvh:8: 'Frames: 5000000' is too large to be real (the rest of the file has room "
            "for at most 15 "
            "frame lines, the reader's limit is 10000000)");
}

// ---- controls: kMaxControlFrames = 1,000,000
// ---------------------------------------------------------

TEST_F(Limits, ControlFrameLimitIsOneMillion) {
  EXPECT_EQ(mamm::control::kMaxControlFrames, 1000000);
}

TEST_F(Limits, WaveCsvRows) {
  EXPECT_EQ(mamm::control::load_wave(file("ok.csv", lines(1000000)), 30).values.rows(), 1000000);
  const std::string p = file("big.csv", lines(1000001));
  EXPECT_EQ(error_of([&] { mamm::control::load_wave(p, 30); }),
            p + ":1000001: more than 1000000 rows (the control limit)");
}

std::string json_values(long long n) {
  std::string s = "{\"fps\": 30, \"values\": [0";
  for (long long i = 1; i < n; ++i) s += ",0";
  return s + "]}";
}

TEST_F(Limits, WaveJsonValues) {
  EXPECT_EQ(mamm::control::load_wave(file("ok.json", json_values(1000000)), 30).values.rows(),
            1000000);
  const std::string p = file("big.json", json_values(1000001));
  EXPECT_EQ(error_of([&] { mamm::control::load_wave(p, 30); }),
            p + ": field 'values' has more than 1000000 entries (the control limit)");
}

TEST_F(Limits, MatrixRows) {
  EXPECT_EQ(mamm::control::load_matrix(file("ok.csv", lines(1000000, "1,2")), 30).values.rows(),
            1000000);
  const std::string p = file("big.csv", lines(1000001, "1,2"));
  EXPECT_EQ(error_of([&] { mamm::control::load_matrix(p, 30); }),
            p + ":1000001: more than 1000000 rows (the control limit)");
}

TEST_F(Limits, LabelSegments) {
  EXPECT_EQ(mamm::control::parse_labels("walk:999999 jump:1\n", "l.txt", 30).values.rows(),
            1000000);
  EXPECT_EQ(error_of([] { mamm::control::parse_labels("walk:999999\njump:2\n", "l.txt", 30); }),
            "l.txt:2: more than 1000000 frames (the control limit)");
  // Seconds count too: 33333.4 s at 30 fps is 1,000,002 frames.
  EXPECT_EQ(error_of([] { mamm::control::parse_labels("walk:33333.4s\n", "l.txt", 30); }),
            "l.txt:1: more than 1000000 frames (the control limit)");
}

TEST_F(Limits, LabelLines) {
  EXPECT_EQ(mamm::control::parse_labels(lines(1000000, "walk"), "l.txt", 30).values.rows(),
            1000000);
  EXPECT_EQ(error_of([] { mamm::control::parse_labels(lines(1000001, "walk"), "l.txt", 30); }),
            "l.txt:1000001: more than 1000000 frames (the control limit)");
}

TEST_F(Limits, DistinctLabels) {
  // kMaxLabels = 1000 bounds the one-hot width (frames x labels doubles).
  EXPECT_EQ(mamm::control::kMaxLabels, 1000);
  std::string ok, over;
  for (int i = 0; i < 1000; ++i) ok.append("l").append(std::to_string(i)).append(":1 ");
  over = ok + "l1000:1\n";
  EXPECT_EQ(mamm::control::parse_labels(ok, "l.txt", 30).values.cols(), 1000);
  EXPECT_EQ(error_of([&] { mamm::control::parse_labels(over, "l.txt", 30); }),
            "l.txt:1: more than 1000 distinct labels (the labels limit)");
  std::string per_line;
  for (int i = 0; i <= 1000; ++i) per_line.append("l").append(std::to_string(i)).append("\n");
  EXPECT_EQ(error_of([&] { mamm::control::parse_labels(per_line, "l.txt", 30); }),
            "l.txt:1001: more than 1000 distinct labels (the labels limit)");
}

// ---- sketches: 1,000,000 points, and at most kMaxControlFrames frames once timed
// -----------------------

std::string json_points(long long n) {
  std::string s = "{\"points\": [[0,0]";
  for (long long i = 1; i < n; ++i) s += ",[" + std::to_string(i % 7) + ",1]";
  return s + "]}";
}

TEST_F(Limits, SketchJsonPoints) {
  const auto strokes = mamm::control::read_sketch(file("ok.json", json_points(1000000)));
  ASSERT_EQ(strokes.size(), 1u);
  EXPECT_EQ(strokes[0].rows(), 1000000);
  const std::string p = file("big.json", json_points(1000001));
  EXPECT_EQ(error_of([&] { mamm::control::read_sketch(p); }),
            p + ": more than 1000000 points (the sketch limit)");
}

TEST_F(Limits, SketchCsvPointsAcrossStrokes) {
  // Two strokes of 500,000 and 500,001 points: the limit counts every stroke.
  const std::string p =
      file("big.csv", "x,y\n" + lines(500000, "1,2") + "\n" + lines(500001, "3,4"));
  EXPECT_EQ(error_of([&] { mamm::control::read_sketch(p); }),
            p + ": more than 1000000 points (the sketch limit)");
}

TEST_F(Limits, SketchSvgPolylinePoints) {
  std::string pts;
  pts.reserve(4 * 1000001);
  for (int i = 0; i < 1000001; ++i) pts += "1,2 ";
  const std::string p = file("big.svg", "<svg><polyline points=\"" + pts + "\"/></svg>\n");
  EXPECT_EQ(error_of([&] { mamm::control::read_sketch(p); }),
            p + ": more than 1000000 points (the sketch limit)");
}

TEST_F(Limits, SketchSvgCurvesCountTheirSamples) {
  // Each C is sampled at 16 points: 62,500 curves after the M make 1,000,001 points.
  std::string d = "M0 0";
  for (int i = 0; i < 62500; ++i) d += " C1 1 2 2 3 3";
  const std::string p = file("curves.svg", "<svg><path d=\"" + d + "\"/></svg>\n");
  EXPECT_EQ(error_of([&] { mamm::control::read_sketch(p); }),
            p + ": more than 1000000 points (the sketch limit)");
}

TEST_F(Limits, SketchDurationIsBoundByTheControlLimit) {
  const mamm::control::SketchOptions o;  // 30 fps
  // 0 .. 33333.3 s at 30 fps is exactly 1,000,000 frames; 33333.4 s is one more.
  const std::string ok = file("ok.json", "{\"points\": [[0, 0, 0], [1, 1, 33333.3]]}");
  EXPECT_EQ(mamm::control::load_sketch(ok, o).values.rows(), 1000000);
  const std::string p = file("long.json", "{\"points\": [[0, 0, 0], [1, 1, 33333.4]]}");
  EXPECT_EQ(error_of([&] { mamm::control::load_sketch(p, o); }),
            p + ": the sketch lasts more than the control limit of 1000000 frames");
}

// ---- audio: kMaxAudioSeconds = 3600 and kMaxAudioFrames = 172,800,000, from the header
// -----------------

// An 8-bit mono PCM WAV header declaring `frames` frames at `rate` Hz, followed by that many bytes
// of silence as a sparse file (the header checks refuse it before a byte is decoded).
std::string sparse_wav(const fs::path& path, uint32_t rate, uint32_t frames) {
  auto le32 = [](std::string& s, uint32_t v) {
    for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  };
  auto le16 = [](std::string& s, uint16_t v) {
    s.push_back(static_cast<char>(v & 0xFF));
    s.push_back(static_cast<char>(v >> 8));
  };
  std::string h = "RIFF";
  le32(h, 36 + frames);
  h += "WAVEfmt ";
  le32(h, 16);
  le16(h, 1);  // PCM
  le16(h, 1);  // mono
  le32(h, rate);
  le32(h, rate);  // bytes per second
  le16(h, 1);     // block align
  le16(h, 8);     // bits per sample
  h += "data";
  le32(h, frames);
  std::ofstream(path, std::ios::binary) << h;
  fs::resize_file(path, h.size() + frames);
  return path.string();
}

TEST_F(Limits, AudioLimitConstants) {
  EXPECT_EQ(mamm::control::kMaxAudioSeconds, 3600.0);
  EXPECT_EQ(mamm::control::kMaxAudioFrames, 172800000);
}

TEST_F(Limits, AudioOneHourReads) {
  if (!mamm::control::audio_supported()) GTEST_SKIP() << "built without audio support";
  const auto clip = mamm::control::read_audio(sparse_wav(dir_ / "hour.wav", 1000, 3600000));
  EXPECT_EQ(clip.frames(), 3600000);
  EXPECT_EQ(clip.seconds(), 3600.0);
}

TEST_F(Limits, AudioLongerThanAnHourIsRefused) {
  if (!mamm::control::audio_supported()) GTEST_SKIP() << "built without audio support";
  const std::string p = sparse_wav(dir_ / "long.wav", 1000, 3601000);
  EXPECT_EQ(error_of([&] { mamm::control::read_audio(p); }),
            p + ": too long: 3601.0 s of audio (3601000 frames at 1000 Hz), the limit is 3600.0 s");
}

TEST_F(Limits, AudioFrameLimitAtHighRates) {
  if (!mamm::control::audio_supported()) GTEST_SKIP() << "built without audio support";
  // 30 minutes at 96 kHz is within the hour, but over the frame limit (one hour at 48 kHz).
  const std::string p = sparse_wav(dir_ / "hires.wav", 96000, 172800001);
  EXPECT_EQ(error_of([&] { mamm::control::read_audio(p); }),
            p + ": too long: 172800001 frames (1800.0 s at 96000 Hz), the limit is 172800000 "
                "frames (one hour at "
                "48 kHz)");
}

}  // namespace
