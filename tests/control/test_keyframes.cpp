// The keyframes file of `mamm align --keyframes`: the three arrays, the time conventions, and
// the exact error texts ("FILE: field: message", "FILE:LINE: invalid JSON ...").
#include <gtest/gtest.h>

#include <string>

#include "control_test_util.hpp"
#include "mamm/control/keyframes.hpp"

using namespace mamm;
using test::io_error_of;
using test::TempDir;

namespace {

// The working rate 30 fps, an original at 120 fps, 3 leading frames trimmed at the working rate.
const control::KeyframeTiming kTiming{30.0, 120.0, 3};

}  // namespace

TEST(ControlKeyframes, AllThreeArrays) {
  TempDir t;
  const std::string p = t.write("k.json", R"({
  "soft": [
    {"control_frame": 5, "frame": 60},
    {"control_time": 1.0, "time": 2.0, "weight": 2.5},
    {"control": [0.5, -1], "frame": 12}
  ],
  "hard": [
    {"control_frame": 0, "frame": 120},
    {"control_time": 0.5, "time": 1.0}
  ],
  "negative": [
    {"first": 200, "last": 240},
    {"from_time": 10, "to_time": 11}
  ]
})");
  const align::Constraints c = control::load_keyframes(p, kTiming);
  ASSERT_EQ(c.soft.size(), 3u);
  // "frame" counts the original's 120 fps frames: 60 -> 0.5 s -> 15 at 30 fps, minus 3 trimmed.
  EXPECT_EQ(c.soft[0].control_frame, 5);
  EXPECT_EQ(c.soft[0].frame, 12);
  EXPECT_EQ(c.soft[0].weight, 1.0);  // the default
  EXPECT_EQ(c.soft[0].control_value.size(), 0);
  // "time" is in seconds: 2 s -> 60 at 30 fps, minus 3; "control_time" 1 s -> control frame 30.
  EXPECT_EQ(c.soft[1].control_frame, 30);
  EXPECT_EQ(c.soft[1].frame, 57);
  EXPECT_EQ(c.soft[1].weight, 2.5);
  // A control value instead of a control frame.
  EXPECT_EQ(c.soft[2].control_frame, -1);
  ASSERT_EQ(c.soft[2].control_value.size(), 2);
  EXPECT_EQ(c.soft[2].control_value[0], 0.5);
  EXPECT_EQ(c.soft[2].control_value[1], -1.0);
  EXPECT_EQ(c.soft[2].frame, 0);  // 12 / 120 s = 3 working frames, minus 3

  ASSERT_EQ(c.hard.size(), 2u);
  EXPECT_EQ(c.hard[0].control_frame, 0);
  EXPECT_EQ(c.hard[0].frame, 27);
  EXPECT_EQ(c.hard[1].control_frame, 15);
  EXPECT_EQ(c.hard[1].frame, 27);

  ASSERT_EQ(c.negative.size(), 2u);
  EXPECT_EQ(c.negative[0].first, 47);
  EXPECT_EQ(c.negative[0].last, 57);
  EXPECT_EQ(c.negative[1].first, 297);
  EXPECT_EQ(c.negative[1].last, 327);
}

TEST(ControlKeyframes, SameRateNoTrim) {
  TempDir t;
  const std::string p = t.write("k.json", R"({"hard": [{"control_frame": 7, "frame": 100}]})");
  const align::Constraints c = control::load_keyframes(p, {30.0, 30.0, 0});
  ASSERT_EQ(c.hard.size(), 1u);
  EXPECT_EQ(c.hard[0].control_frame, 7);
  EXPECT_EQ(c.hard[0].frame, 100);
  EXPECT_TRUE(c.soft.empty());
  EXPECT_TRUE(c.negative.empty());
}

TEST(ControlKeyframes, EmptyObjectAndEmptyArrays) {
  TempDir t;
  EXPECT_TRUE(control::load_keyframes(t.write("a.json", "{}"), kTiming).empty());
  EXPECT_TRUE(control::load_keyframes(
                  t.write("b.json", R"({"soft": [], "hard": [], "negative": []})"), kTiming)
                  .empty());
}

TEST(ControlKeyframes, FieldErrors) {
  TempDir t;
  struct Case {
    const char* text;
    const char* message;  // after "FILE: "
  };
  const Case cases[] = {
      {R"({"soft": [], "keyframes": []})",
       "keyframes: unknown field (expected \"soft\", \"hard\" or \"negative\")"},
      {R"([])", "(top level): expected an object with \"soft\", \"hard\" and \"negative\" arrays"},
      {R"({"soft": {}})", "soft: expected an array"},
      {R"({"hard": 3})", "hard: expected an array"},
      {R"({"hard": [3]})", "hard[0]: expected an object"},
      {R"({"soft": [{"control_frame": 1}]})",
       "soft[0]: needs \"frame\" (a frame of the original) or \"time\" (seconds)"},
      {R"({"hard": [{"control_frame": 1, "frame": 2}, {"control_frame": 2}]})",
       "hard[1]: needs \"frame\" (a frame of the original) or \"time\" (seconds)"},
      {R"({"hard": [{"frame": 1}]})", "hard[0]: needs \"control_frame\" or \"control_time\""},
      {R"({"soft": [{"frame": 1}]})", "soft[0]: needs \"control_frame\" or \"control_time\""},
      {R"({"hard": [{"control_frame": 1, "frame": 2.5}]})",
       "hard[0].frame: expected a whole number"},
      {R"({"hard": [{"control_frame": 1.5, "frame": 2}]})",
       "hard[0].control_frame: expected a whole number"},
      {R"({"hard": [{"control_frame": 1, "frame": "2"}]})", "hard[0].frame: expected a number"},
      {R"({"hard": [{"control_frame": 1, "time": null}]})", "hard[0].time: expected a number"},
      {R"({"hard": [{"control_time": "0", "frame": 1}]})",
       "hard[0].control_time: expected a number"},
      {R"({"soft": [{"control_frame": 1, "frame": 2, "weight": 0}]})",
       "soft[0].weight: must be > 0"},
      {R"({"soft": [{"control_frame": 1, "frame": 2, "weight": -1.5}]})",
       "soft[0].weight: must be > 0"},
      {R"({"soft": [{"control_frame": 1, "frame": 2, "weight": "heavy"}]})",
       "soft[0].weight: expected a number"},
      {R"({"soft": [{"control": [], "frame": 2}]})",
       "soft[0].control: expected an array of numbers"},
      {R"({"soft": [{"control": ["a"], "frame": 2}]})",
       "soft[0].control: expected an array of numbers"},
      {R"({"soft": [{"control": 0.5, "frame": 2}]})",
       "soft[0].control: expected an array of numbers"},
      {R"({"negative": [{"first": 1}]})",
       "negative[0]: needs \"last\" (a frame of the original) or \"to_time\" (seconds)"},
      {R"({"negative": [{"last": 1}]})",
       "negative[0]: needs \"first\" (a frame of the original) or \"from_time\" (seconds)"},
      {R"({"negative": [{"first": 1.5, "last": 4}]})",
       "negative[0].first: expected a whole number"},
  };
  for (const Case& c : cases) {
    const std::string p = t.write("k.json", c.text);
    EXPECT_EQ(io_error_of([&] { control::load_keyframes(p, kTiming); }), p + ": " + c.message)
        << c.text;
  }
}

TEST(ControlKeyframes, JsonSyntaxErrorNamesTheLine) {
  TempDir t;
  const std::string p =
      t.write("k.json", "{\n  \"hard\": [\n    {\"control_frame\": 1, \"frame\": 2,}\n  ]\n}\n");
  EXPECT_EQ(
      io_error_of([&] { control::load_keyframes(p, kTiming); }),
      p + ":3: invalid JSON (expected {\"soft\": [...], \"hard\": [...], \"negative\": [...]})");
  const std::string q = t.write("empty.json", "");
  EXPECT_EQ(
      io_error_of([&] { control::load_keyframes(q, kTiming); }),
      q + ":1: invalid JSON (expected {\"soft\": [...], \"hard\": [...], \"negative\": [...]})");
}

TEST(ControlKeyframes, MissingFile) {
  TempDir t;
  const std::string p = t.path("none.json");
  EXPECT_EQ(io_error_of([&] { control::load_keyframes(p, kTiming); }),
            p + ": cannot open: No such file or directory");
}
