// Control loaders (waveform, labels, matrix, motion), kind inference, and their exact error texts:
// "FILE:LINE: message" where a line applies, "FILE: message" otherwise.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "control_test_util.hpp"
#include "mamm/control/load.hpp"
#include "mamm/motion/features.hpp"
#include "test_data.hpp"

using namespace mamm;
using control::Kind;
using test::io_error_of;
using test::TempDir;

// ---------------------------------------------------------------------------------------------
// Waveform, CSV

TEST(ControlWave, CsvWithCommentsHeaderAndBlankLines) {
  TempDir t;
  const std::string p = t.write(
      "w.csv",
      "# a sine, sampled by hand\nvalue\n1\n2.5\n\n# a comment between values\n-3\n+4\n  5e-1  \n");
  const control::Sequence s = control::load_wave(p, 24.0);
  EXPECT_EQ(s.kind, "wave");
  EXPECT_EQ(s.fps, 24.0);
  ASSERT_EQ(s.frames(), 5);
  ASSERT_EQ(s.dims(), 1);
  EXPECT_EQ(s.values(0, 0), 1.0);
  EXPECT_EQ(s.values(1, 0), 2.5);
  EXPECT_EQ(s.values(2, 0), -3.0);
  EXPECT_EQ(s.values(3, 0), 4.0);
  EXPECT_EQ(s.values(4, 0), 0.5);
  EXPECT_TRUE(s.labels.empty());
}

TEST(ControlWave, CsvWithCrlfAndCrEndings) {
  TempDir t;
  const control::Sequence a =
      control::load_wave(t.write("crlf.csv", "value\r\n1\r\n2\r\n# c\r\n3\r\n"), 30.0);
  ASSERT_EQ(a.frames(), 3);
  EXPECT_EQ(a.values(2, 0), 3.0);
  const control::Sequence b = control::load_wave(t.write("cr.csv", "1\r2\r3"), 30.0);
  ASSERT_EQ(b.frames(), 3);
  EXPECT_EQ(b.values(1, 0), 2.0);
}

TEST(ControlWave, CsvErrorLineCountsHeaderCommentsAndBlankLines) {
  TempDir t;
  const std::string p = t.write("bad.csv", "value\r\n# comment\r\n1\r\n\r\n2\r\nabc\r\n3\r\n");
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, 30.0); }),
            p + ":6: value 1 ('abc') is not a number");
}

TEST(ControlWave, CsvNonNumberAfterNumericFirstLine) {
  TempDir t;
  const std::string p = t.write("bad.csv", "1\n2\n3x\n");
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, 30.0); }),
            p + ":3: value 1 ('3x') is not a number");
}

TEST(ControlWave, CsvNonFinite) {
  TempDir t;
  const std::string a = t.write("nan.csv", "1\nnan\n");
  EXPECT_EQ(io_error_of([&] { control::load_wave(a, 30.0); }),
            a + ":2: value 1 is not finite ('nan')");
  const std::string b = t.write("inf.csv", "value\n-inf\n");
  EXPECT_EQ(io_error_of([&] { control::load_wave(b, 30.0); }),
            b + ":2: value 1 is not finite ('-inf')");
}

TEST(ControlWave, CsvEmptyCommentsOnlyOrHeaderOnly) {
  TempDir t;
  for (const char* text : {"", "\n\n", "# nothing here\n# at all\n", "value\n"}) {
    const std::string p = t.write("empty.csv", text);
    EXPECT_EQ(io_error_of([&] { control::load_wave(p, 30.0); }),
              p + ": no values (expected one row of numbers per frame)")
        << "text: " << text;
  }
}

TEST(ControlWave, CsvWithSeveralColumnsIsNotAWaveform) {
  TempDir t;
  const std::string p = t.write("two.csv", "1,2\n3,4\n");
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, 30.0); }),
            p + ": a waveform has one value per line, this file has 2 (read it as the control type "
                "matrix)");
}

TEST(ControlWave, CsvBadRate) {
  TempDir t;
  const std::string p = t.write("w.csv", "1\n2\n");
  const std::string msg =
      p + ": the control rate (control_fps) must be a number from 0 to 10000 (exclusive of 0)";
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, 0.0); }), msg);
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, -30.0); }), msg);
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, 20000.0); }), msg);
}

TEST(ControlWave, MissingFile) {
  TempDir t;
  const std::string p = t.path("nope.csv");
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, 30.0); }),
            p + ": cannot open: No such file or directory");
}

// ---------------------------------------------------------------------------------------------
// Waveform, JSON

TEST(ControlWave, JsonFpsIsHonoured) {
  TempDir t;
  const std::string p = t.write("w.json", R"({"fps": 60, "values": [0, 0.5, 1, -2]})");
  const control::Sequence s = control::load_wave(p, 30.0);
  EXPECT_EQ(s.kind, "wave");
  EXPECT_EQ(s.fps, 60.0);
  ASSERT_EQ(s.frames(), 4);
  ASSERT_EQ(s.dims(), 1);
  EXPECT_EQ(s.values(1, 0), 0.5);
  EXPECT_EQ(s.values(3, 0), -2.0);
}

TEST(ControlWave, RangeKeepsTheFramesOfThoseSeconds) {
  TempDir t;
  const std::string p =
      t.write("w.json", R"({"fps": 10, "values": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]})");
  control::LoadOptions o;
  o.start = 0.2;
  o.end = 0.55;
  const control::Sequence s = control::load(p, Kind::Wave, o);
  ASSERT_EQ(s.frames(), 4);  // frames at 0.2, 0.3, 0.4, 0.5 s
  EXPECT_EQ(s.values(0, 0), 2.0);
  EXPECT_EQ(s.values(3, 0), 5.0);
  o.end = 100;  // an end past the control ends with it
  EXPECT_EQ(control::load(p, Kind::Wave, o).frames(), 8);
  o.start = 1.0;
  EXPECT_EQ(io_error_of([&] { control::load(p, Kind::Wave, o); }),
            p + ": the range from 1 s starts at or after the end of the control (1 s)");
  o.start = 0.5;
  o.end = 0.5;
  EXPECT_THROW(control::load(p, Kind::Wave, o), std::invalid_argument);
}

TEST(ControlWave, JsonWithoutFpsTakesTheDefaultRate) {
  TempDir t;
  const std::string p = t.write("w.json", "{\r\n  \"values\": [1, 2, 3]\r\n}\r\n");
  const control::Sequence s = control::load_wave(p, 25.0);
  EXPECT_EQ(s.fps, 25.0);
  EXPECT_EQ(s.frames(), 3);
}

TEST(ControlWave, JsonContentIsRecognisedWhateverTheExtension) {
  TempDir t;
  const std::string p = t.write("w.csv", "  {\"fps\": 10, \"values\": [1, 2]}\n");
  const control::Sequence s = control::load_wave(p, 30.0);
  EXPECT_EQ(s.fps, 10.0);
  EXPECT_EQ(s.frames(), 2);
}

TEST(ControlWave, JsonSyntaxErrorNamesTheLine) {
  TempDir t;
  const std::string p = t.write("bad.json", "{\n  \"fps\": 30,\n  \"values\": [1, 2,, 3]\n}\n");
  EXPECT_EQ(io_error_of([&] { control::load_wave(p, 30.0); }),
            p + ":3: invalid JSON (expected {\"fps\": F, \"values\": [...]})");
  // A file that ends early: the error is on its last line.
  const std::string q = t.write("truncated.json", "{\n  \"values\": [1, 2\n");
  EXPECT_EQ(io_error_of([&] { control::load_wave(q, 30.0); }),
            q + ":2: invalid JSON (expected {\"fps\": F, \"values\": [...]})");
}

TEST(ControlWave, JsonFieldErrors) {
  TempDir t;
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {R"({"fps": 30})", "field 'values' must be an array of numbers"},
      {R"({"values": 3})", "field 'values' must be an array of numbers"},
      {R"({"values": []})", "field 'values' is empty"},
      {R"({"values": [1, "two", 3]})", "field 'values' entry 2 is not a number"},
      {R"({"values": [1, null]})", "field 'values' entry 2 is not a number"},
      {R"({"values": [[1], [2]]})", "field 'values' entry 1 is not a number"},
      {R"({"fps": "fast", "values": [1]})", "field 'fps' must be a number"},
      {R"({"fps": 0, "values": [1]})",
       "field 'fps' must be a number from 0 to 10000 (exclusive of 0)"},
      {R"({"fps": -24, "values": [1]})",
       "field 'fps' must be a number from 0 to 10000 (exclusive of 0)"},
      {R"([1, 2, 3])", "expected a JSON object {\"fps\": F, \"values\": [...]}"},
  };
  for (const Case& c : cases) {
    const std::string p = t.write("w.json", c.text);
    EXPECT_EQ(io_error_of([&] { control::load_wave(p, 30.0); }), p + ": " + c.message) << c.text;
  }
}

// ---------------------------------------------------------------------------------------------
// Labels

TEST(ControlLabels, SegmentsInFramesAndSeconds) {
  TempDir t;
  const std::string p = t.write("l.txt", "walk:60 jump:1.5s walk:60\n");
  const control::Sequence s = control::load_labels(p, 30.0);
  EXPECT_EQ(s.kind, "labels");
  EXPECT_EQ(s.fps, 30.0);
  ASSERT_EQ(s.frames(), 60 + 45 + 60);
  ASSERT_EQ(s.dims(), 2);
  EXPECT_EQ(s.labels, (std::vector<std::string>{"walk", "jump"}));
  for (int f = 0; f < s.frames(); ++f) {
    const int expected = (f >= 60 && f < 105) ? 1 : 0;
    EXPECT_EQ(s.values(f, expected), 1.0) << f;
    EXPECT_EQ(s.values(f, 1 - expected), 0.0) << f;
  }
  // Seconds count at the rate given: 1.5 s at 20 fps is 30 frames; frame counts do not change.
  const control::Sequence s20 = control::load_labels(p, 20.0);
  EXPECT_EQ(s20.fps, 20.0);
  EXPECT_EQ(s20.frames(), 60 + 30 + 60);
  EXPECT_EQ(s20.values(89, 1), 1.0);
  EXPECT_EQ(s20.values(90, 0), 1.0);
}

TEST(ControlLabels, SegmentsOverSeveralLinesWithCommentsAndCommas) {
  TempDir t;
  const std::string p = t.write("l.txt", "run:2\r\n\r\n# then\r\nwalk:3, jump:1\r\nrun:1\r\n");
  const control::Sequence s = control::load_labels(p, 30.0);
  EXPECT_EQ(s.labels, (std::vector<std::string>{"run", "walk", "jump"}));
  ASSERT_EQ(s.frames(), 7);
  const int expected[] = {0, 0, 1, 1, 1, 2, 0};
  for (int f = 0; f < 7; ++f) {
    EXPECT_EQ(s.values.row(f).sum(), 1.0) << f;
    EXPECT_EQ(s.values(f, expected[f]), 1.0) << f;
  }
}

TEST(ControlLabels, OneLabelPerLineInOrderOfFirstAppearance) {
  TempDir t;
  const std::string p =
      t.write("l.labels", "idle\nwalk\n\nwalk\n# comment\nidle\n  left turn  \r\nwalk\n");
  const control::Sequence s = control::load_labels(p, 24.0);
  EXPECT_EQ(s.fps, 24.0);
  EXPECT_EQ(s.labels, (std::vector<std::string>{"idle", "walk", "left turn"}));
  ASSERT_EQ(s.frames(), 6);
  ASSERT_EQ(s.dims(), 3);
  const int expected[] = {0, 1, 1, 0, 2, 1};
  for (int f = 0; f < 6; ++f) {
    EXPECT_EQ(s.values.row(f).sum(), 1.0) << f;
    EXPECT_EQ(s.values(f, expected[f]), 1.0) << f;
  }
}

TEST(ControlLabels, SegmentErrors) {
  TempDir t;
  struct Case {
    const char* text;
    const char* message;  // after "FILE:"
  };
  const Case cases[] = {
      {"walk:60 jump walk:60\n",
       "1: segment 'jump' is not LABEL:COUNT (e.g. walk:60 or jump:1.5s)"},
      {"walk:60\n:30\n", "2: segment ':30' is not LABEL:COUNT (e.g. walk:60 or jump:1.5s)"},
      {"# header\nwalk:60\njump:\n",
       "3: segment 'jump:': the count must be a positive number of frames, or seconds with an 's' "
       "suffix"},
      {"walk:0\n",
       "1: segment 'walk:0': the count must be a positive number of frames, or seconds with an 's' "
       "suffix"},
      {"walk:-5\n",
       "1: segment 'walk:-5': the count must be a positive number of frames, or seconds with an "
       "'s' suffix"},
      {"walk:-1s\n",
       "1: segment 'walk:-1s': the count must be a positive number of frames, or seconds with an "
       "'s' suffix"},
      {"walk:0s\n",
       "1: segment 'walk:0s': the count must be a positive number of frames, or seconds with an "
       "'s' suffix"},
      {"walk:ten\n",
       "1: segment 'walk:ten': the count must be a positive number of frames, or seconds with an "
       "'s' suffix"},
      {"walk:s\n",
       "1: segment 'walk:s': the count must be a positive number of frames, or seconds with an 's' "
       "suffix"},
      {"walk:inf\n",
       "1: segment 'walk:inf': the count must be a positive number of frames, or seconds with an "
       "'s' suffix"},
      {"walk:60 jump:2.5\n",
       "1: segment 'jump:2.5': a frame count must be a whole number (add 's' for seconds)"},
      {"walk:0.01s\n", "1: segment 'walk:0.01s' is shorter than one frame"},
      {"walk:2000000\n", "1: more than 1000000 frames (the control limit)"},
  };
  for (const Case& c : cases) {
    const std::string p = t.write("l.txt", c.text);
    EXPECT_EQ(io_error_of([&] { control::load_labels(p, 30.0); }), p + ":" + c.message) << c.text;
  }
}

TEST(ControlLabels, EmptyAndBadRate) {
  TempDir t;
  for (const char* text : {"", "\n", "# only a comment\n"}) {
    const std::string p = t.write("l.txt", text);
    EXPECT_EQ(io_error_of([&] { control::load_labels(p, 30.0); }),
              p + ": no labels (expected segments like 'walk:60 jump:30' or one label per line)");
  }
  const std::string p = t.write("l.txt", "walk:3\n");
  EXPECT_EQ(
      io_error_of([&] { control::load_labels(p, 0.0); }),
      p + ": the control rate (control_fps) must be a number from 0 to 10000 (exclusive of 0)");
}

// ---------------------------------------------------------------------------------------------
// Matrix

TEST(ControlMatrix, CommaSeparatedWithHeader) {
  TempDir t;
  const std::string p = t.write("m.csv", "x,y,z\n1,2,3\n# c\n4, 5 ,6\n");
  const control::Sequence s = control::load_matrix(p, 50.0);
  EXPECT_EQ(s.kind, "matrix");
  EXPECT_EQ(s.fps, 50.0);
  ASSERT_EQ(s.frames(), 2);
  ASSERT_EQ(s.dims(), 3);
  Eigen::MatrixXd expected(2, 3);
  expected << 1, 2, 3, 4, 5, 6;
  EXPECT_EQ(s.values, expected);
}

TEST(ControlMatrix, WhitespaceSeparated) {
  TempDir t;
  const std::string p = t.write("m.txt", "1 2\t3\r\n  4   5 6  \r\n-7 8e1 9\r\n");
  const control::Sequence s = control::load_matrix(p, 30.0);
  ASSERT_EQ(s.frames(), 3);
  ASSERT_EQ(s.dims(), 3);
  EXPECT_EQ(s.values(1, 1), 5.0);
  EXPECT_EQ(s.values(2, 0), -7.0);
  EXPECT_EQ(s.values(2, 1), 80.0);
}

TEST(ControlMatrix, OneColumnIsAMatrixToo) {
  TempDir t;
  const control::Sequence s = control::load_matrix(t.write("m.csv", "1\n2\n"), 30.0);
  EXPECT_EQ(s.frames(), 2);
  EXPECT_EQ(s.dims(), 1);
}

TEST(ControlMatrix, Errors) {
  TempDir t;
  struct Case {
    const char* text;
    const char* message;  // after "FILE"
  };
  const Case cases[] = {
      {"1,2,3\n4,5\n", ":2: expected 3 values (as on the first row), found 2"},
      {"a,b\n# c\n1,2\n\n3,4,5\n", ":5: expected 2 values (as on the first row), found 3"},
      {"1 2\n3 4 5\n", ":2: expected 2 values (as on the first row), found 3"},
      {"1,2\n3,x\n", ":2: value 2 ('x') is not a number"},
      {"1,2\n3,,4\n", ":2: value 2 ('') is not a number"},
      {"1,2\n3,nan\n", ":2: value 2 is not finite ('nan')"},
      {"", ": no values (expected one row of numbers per frame)"},
      {"a,b,c\n", ": no values (expected one row of numbers per frame)"},
  };
  for (const Case& c : cases) {
    const std::string p = t.write("m.csv", c.text);
    EXPECT_EQ(io_error_of([&] { control::load_matrix(p, 30.0); }), p + c.message) << c.text;
  }
}

// ---------------------------------------------------------------------------------------------
// Motion

TEST(ControlMotion, BvhEncodedWithTheSameFeatures) {
  const std::string p = (test::repo_data() / "cmu_01_01_30fps.bvh").string();
  const control::Sequence s = control::load_motion(p);
  EXPECT_EQ(s.kind, "motion");
  EXPECT_EQ(s.fps, 30.0);
  EXPECT_EQ(s.frames(), 688);
  EXPECT_EQ(s.dims(), 4 + 9 * 31);
  EXPECT_TRUE(s.values.allFinite());
  // Each 3x3 block is a rotation matrix: rows of unit length.
  for (int j = 0; j < 31; ++j) {
    const double n = s.values.block(100, motion::FeatureLayout::block(j), 1, 3).norm();
    EXPECT_NEAR(n, 1.0, 1e-9) << j;
  }
}

TEST(ControlMotion, Errors) {
  TempDir t;
  const std::string missing = t.path("missing.bvh");
  EXPECT_EQ(io_error_of([&] { control::load_motion(missing); }),
            missing + ": cannot open: No such file or directory");
  const std::string empty = t.write("empty.bvh", "");
  EXPECT_EQ(io_error_of([&] { control::load_motion(empty); }),
            empty + ": empty file (expected 'HIERARCHY')");
}

// ---------------------------------------------------------------------------------------------
// Kinds

TEST(ControlKind, ParseKind) {
  EXPECT_EQ(control::parse_kind("wave"), Kind::Wave);
  EXPECT_EQ(control::parse_kind("labels"), Kind::Labels);
  EXPECT_EQ(control::parse_kind("matrix"), Kind::Matrix);
  EXPECT_EQ(control::parse_kind("motion"), Kind::Motion);
  EXPECT_EQ(control::parse_kind("audio"), Kind::Audio);
  try {
    control::parse_kind("video");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(
        e.what(),
        "unknown control type 'video' (expected wave, labels, matrix, motion, sketch or audio)");
  }
}

TEST(ControlKind, InferredFromTheExtension) {
  TempDir t;
  EXPECT_EQ(control::infer_kind("a/b/walk.bvh"), Kind::Motion);
  EXPECT_EQ(control::infer_kind("walk.BVH"), Kind::Motion);
  EXPECT_EQ(control::infer_kind("plan.txt"), Kind::Labels);
  EXPECT_EQ(control::infer_kind("plan.labels"), Kind::Labels);
  EXPECT_EQ(control::infer_kind("sine.json"), Kind::Wave);
  // .csv: read to count the columns of the first data row.
  EXPECT_EQ(control::infer_kind(t.write("one.csv", "# c\nvalue\n1\n2\n")), Kind::Wave);
  EXPECT_EQ(control::infer_kind(t.write("ONE.CSV", "1\n2\n")), Kind::Wave);
  EXPECT_EQ(control::infer_kind(t.write("empty.csv", "")), Kind::Wave);
  EXPECT_EQ(control::infer_kind(t.write("two.csv", "1,2\n3,4\n")), Kind::Matrix);
  EXPECT_EQ(control::infer_kind(t.write("header.csv", "# c\nx,y\n1,2\n")), Kind::Matrix);
  EXPECT_EQ(control::infer_kind(t.write("spaces.csv", "1 2 3\n")), Kind::Matrix);
  EXPECT_EQ(control::infer_kind(t.write("tabs.tsv", "1\t2\n")), Kind::Matrix);
}

TEST(ControlKind, InferErrors) {
  TempDir t;
  EXPECT_EQ(io_error_of([] { control::infer_kind("c.dat"); }),
            "c.dat: cannot tell the control type from the extension '.dat' (give the control type: "
            "wave, labels, "
            "matrix, motion, sketch or audio)");
  EXPECT_EQ(io_error_of([] { control::infer_kind("control"); }),
            "control: cannot tell the control type from the extension '' (give the control type: "
            "wave, labels, "
            "matrix, motion, sketch or audio)");
  const std::string missing = t.path("missing.csv");
  EXPECT_EQ(io_error_of([&] { control::infer_kind(missing); }),
            missing + ": cannot open: No such file or directory");
}

TEST(ControlKind, LoadDispatchesOnTheKind) {
  TempDir t;
  const std::string csv = t.write("c.csv", "1\n2\n3\n");
  EXPECT_EQ(control::load(csv, Kind::Wave, 30.0).kind, "wave");
  EXPECT_EQ(control::load(csv, Kind::Matrix, 30.0).kind, "matrix");
  const control::Sequence labels = control::load(t.write("l.txt", "a:2 b:1"), Kind::Labels, 15.0);
  EXPECT_EQ(labels.kind, "labels");
  EXPECT_EQ(labels.fps, 15.0);
  EXPECT_EQ(labels.frames(), 3);
  // A BVH states its own rate: the fps argument does not apply.
  const control::Sequence m =
      control::load((test::repo_data() / "cmu_01_01_30fps.bvh").string(), Kind::Motion, 60.0);
  EXPECT_EQ(m.kind, "motion");
  EXPECT_EQ(m.fps, 30.0);
}

TEST(ControlRegressions, CommentWithColonKeepsOneLabelPerLine) {
  const test::TempDir dir;
  const std::string path =
      dir.write("l.txt", "# one label per line: walk then jump\nwalk\nwalk\njump\n");
  const control::Sequence s = control::load_labels(path, 30.0);
  EXPECT_EQ(s.frames(), 3);
  EXPECT_EQ(s.labels, (std::vector<std::string>{"walk", "jump"}));
}

TEST(ControlRegressions, FirstValueIsNeverDroppedSilently) {
  const test::TempDir dir;
  // A typo on the first line is an error, not a header.
  const std::string typo = dir.write("t.csv", "0.x1\n2\n3\n");
  EXPECT_EQ(test::io_error_of([&] { control::load_wave(typo, 30.0); }),
            typo + ":1: value 1 ('0.x1') is not a number");
  // A UTF-8 byte order mark is not part of the first value.
  const std::string bom = dir.write("b.csv",
                                    "\xEF\xBB\xBF"
                                    "1\n2\n3\n");
  const control::Sequence s = control::load_wave(bom, 30.0);
  ASSERT_EQ(s.frames(), 3);
  EXPECT_EQ(s.values(0, 0), 1.0);
}

TEST(ControlRegressions, DistinctLabelsAreLimited) {
  // Found by fuzzing: 7 KB of labels asked for 7.9 GB (frames x labels one-hot doubles).
  TempDir t;
  std::string text = "a:5";
  for (int i = 0; i < 1000; ++i) text += " l" + std::to_string(i) + ":1";
  const std::string path = t.write("many.txt", text + "\n");
  EXPECT_EQ(io_error_of([&] { control::load_labels(path, 30.0); }),
            path + ":1: more than 1000 distinct labels (the labels limit)");
}

TEST(ControlRegressions, OneHotCellsAreBounded) {
  // Found by fuzzing: 999 labels over 990,000 frames asked for 7.9 GB.
  TempDir t;
  std::string text = "a:990000";
  for (int i = 0; i < 998; ++i) text.append(" l").append(std::to_string(i)).append(":1");
  const std::string path = t.write("cells.txt", text + "\n");
  EXPECT_EQ(io_error_of([&] { control::load_labels(path, 30.0); }),
            path + ": 990998 frames x 999 labels is more than the 50000000 one-hot cells allowed");
}
