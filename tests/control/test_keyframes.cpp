// The keyframes file of `mamm align --keyframes`: the three arrays, the time conventions, and
// the exact error texts ("FILE: field: message", "FILE:LINE: invalid JSON ...").
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "control_test_util.hpp"
#include "mamm/control/keyframes.hpp"

using namespace mamm;
using test::io_error_of;
using test::TempDir;

namespace {

// The working rate 30 fps, an original at 120 fps, 3 leading frames trimmed at the working rate.
control::KeyframeTiming timing(double fps, double original_fps, int trimmed) {
  control::KeyframeTiming t;
  t.fps = fps;
  t.original_fps = original_fps;
  t.trimmed = trimmed;
  return t;
}

const control::KeyframeTiming kTiming = timing(30.0, 120.0, 3);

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
  const align::Constraints c = control::load_keyframes(p, timing(30.0, 30.0, 0));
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
       "soft[0]: needs \"original_frame\" (a frame of the original file) or \"original_time\" "
       "(seconds)"},
      {R"({"hard": [{"control_frame": 1, "frame": 2}, {"control_frame": 2}]})",
       "hard[1]: needs \"original_frame\" (a frame of the original file) or \"original_time\" "
       "(seconds)"},
      {R"({"hard": [{"frame": 1}]})",
       "hard[0]: needs \"output_frame\" (a frame of the output) or \"output_time\" (seconds)"},
      {R"({"soft": [{"frame": 1}]})",
       "soft[0]: needs \"output_frame\" (a frame of the output) or \"output_time\" (seconds)"},
      {R"({"hard": [{"output_frame": 1, "control_frame": 1, "frame": 2}]})",
       "hard[0]: give only one of \"output_frame\" and \"control_frame\""},
      {R"({"hard": [{"output_frame": 1, "original_frame": 2, "time": 1}]})",
       "hard[0]: give only one of \"original_frame\" and \"time\""},
      {R"({"soft": [{"control": [1], "output_frame": 1, "original_frame": 2}]})",
       "soft[0]: give only one of \"control\" and \"output_frame\""},
      {R"({"negative": [{"original_frames": [1]}]})",
       "negative[0].original_frames: expected [first, last]"},
      {R"({"negative": [{"original_frames": [1, 2], "first": 1}]})",
       "negative[0]: give \"original_frames\" alone"},
      {R"({"hard": [{"output_frame": 1, "original_frame": 2, "point": [1, 2]}]})",
       "hard[0].point: unknown field (expected \"output_frame\", \"output_time\", "
       "\"control_frame\", \"control_time\", \"original_frame\", \"original_time\", \"frame\", "
       "\"time\", \"clip\")"},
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
       "negative[0]: needs \"original_frames\": [first, last] (frames of the original file) or "
       "\"original_times\": [from, to] (seconds)"},
      {R"({"negative": [{"last": 1}]})",
       "negative[0]: needs \"original_frames\": [first, last] (frames of the original file) or "
       "\"original_times\": [from, to] (seconds)"},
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

// The new names say what they count; the old ones (File) still read the same frames.
TEST(ControlKeyframes, NewNamesMatchTheOldOnes) {
  TempDir t;
  const std::string old_names = t.write("old.json", R"({
  "soft": [{"control_frame": 5, "frame": 60}, {"control_time": 1.0, "time": 2.0, "weight": 2.5}],
  "hard": [{"control_frame": 0, "frame": 120}],
  "negative": [{"first": 200, "last": 240}, {"from_time": 10, "to_time": 11}]
})");
  const std::string new_names = t.write("new.json", R"({
  "soft": [{"output_frame": 5, "original_frame": 60}, {"output_time": 1.0, "original_time": 2.0, "weight": 2.5}],
  "hard": [{"output_frame": 0, "original_frame": 120}],
  "negative": [{"original_frames": [200, 240]}, {"original_times": [10, 11]}]
})");
  const align::Constraints a = control::load_keyframes(old_names, kTiming);
  const align::Constraints b = control::load_keyframes(new_names, kTiming);
  ASSERT_EQ(a.soft.size(), 2u);
  ASSERT_EQ(b.soft.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a.soft[i].frame, b.soft[i].frame);
    EXPECT_EQ(a.soft[i].control_frame, b.soft[i].control_frame);
    EXPECT_EQ(a.soft[i].weight, b.soft[i].weight);
  }
  EXPECT_EQ(b.soft[1].frame, 57);
  EXPECT_EQ(b.soft[1].control_frame, 30);
  ASSERT_EQ(b.hard.size(), 1u);
  EXPECT_EQ(b.hard[0].frame, 27);
  ASSERT_EQ(b.negative.size(), 2u);
  EXPECT_EQ(b.negative[0].first, a.negative[0].first);
  EXPECT_EQ(b.negative[0].last, a.negative[0].last);
  EXPECT_EQ(b.negative[1].first, 297);
  EXPECT_EQ(b.negative[1].last, 327);
}

// A raw control value goes through the control's normalisation (a sketch's canvas map).
TEST(ControlKeyframes, ControlValueThroughTheCanvasMap) {
  control::KeyframeTiming t = kTiming;
  t.control_offset = Eigen::RowVectorXd(2);
  t.control_offset << 100.0, 50.0;
  t.control_scale = 0.01;
  const nlohmann::json j =
      nlohmann::json::parse(R"({"soft": [{"control": [300, 150], "original_frame": 12}]})");
  const align::Constraints c = control::keyframes_from_json(j, t);
  ASSERT_EQ(c.soft.size(), 1u);
  ASSERT_EQ(c.soft[0].control_value.size(), 2);
  EXPECT_DOUBLE_EQ(c.soft[0].control_value[0], 2.0);
  EXPECT_DOUBLE_EQ(c.soft[0].control_value[1], 1.0);
  // Another width than the map's is left as given (Constraints::validate refuses it later).
  const nlohmann::json k =
      nlohmann::json::parse(R"({"soft": [{"control": [0.5], "original_frame": 12}]})");
  EXPECT_EQ(control::keyframes_from_json(k, t).soft[0].control_value[0], 0.5);
}

// The studio's legacy names: working frames of the original, and "time" on the drawing's own
// clock (before options.seconds stretched it).
TEST(ControlKeyframes, StudioLegacyNames) {
  control::KeyframeTiming t = timing(30.0, 120.0, 3);
  t.control_frames_given = 31;  // 1 s drawn
  t.output_frames = 61;         // stretched to 2 s
  const nlohmann::json j = nlohmann::json::parse(R"({
    "soft": [{"point": [1, 2], "frame": 40}, {"time": 0.5, "frame": 7}],
    "hard": [{"control_frame": 3, "frame": 9}, {"output_time": 1.0, "original_time": 1.0}],
    "negative": [{"first": 100, "last": 120}]
  })");
  const align::Constraints c = control::keyframes_from_json(j, t, control::KeyframeNames::Studio);
  ASSERT_EQ(c.soft.size(), 2u);
  EXPECT_EQ(c.soft[0].frame, 40);
  EXPECT_EQ(c.soft[0].control_value.size(), 2);
  EXPECT_EQ(c.soft[1].control_frame, 30);  // 0.5 s of the 1 s drawing = frame 15 of 31 -> 30 of 61
  EXPECT_EQ(c.soft[1].frame, 7);
  ASSERT_EQ(c.hard.size(), 2u);
  EXPECT_EQ(c.hard[0].control_frame, 3);
  EXPECT_EQ(c.hard[0].frame, 9);
  EXPECT_EQ(c.hard[1].control_frame, 30);
  EXPECT_EQ(c.hard[1].frame, 27);
  ASSERT_EQ(c.negative.size(), 1u);
  EXPECT_EQ(c.negative[0].first, 100);
  EXPECT_EQ(c.negative[0].last, 120);
  // The file's old names are not the studio's: "control_time" is unknown there.
  const nlohmann::json bad =
      nlohmann::json::parse(R"({"hard": [{"control_time": 1, "frame": 2}]})");
  EXPECT_THROW(control::keyframes_from_json(bad, t, control::KeyframeNames::Studio),
               control::KeyframeError);
}
