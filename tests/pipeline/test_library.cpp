// A library of clips as the original (issue 19, item 1): three real takes of different actions on
// one skeleton (../shared/data/motion/cmu_cc_library: modern dance, basketball dribble, walk),
// each prepared on its own and concatenated. No plan column is a patch spanning two clips, the
// provenance names frames inside their clip and the shares sum to 1, a keyframe naming a clip
// lands in that clip, a labels control draws each label from one clip (purity by clip >= 0.9,
// the target), a one-clip library is exactly the single original, and folder expansion
// and skeleton mismatches behave as documented.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "mamm/control/keyframes.hpp"
#include "mamm/control/load.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/physical_quality.hpp"
#include "mamm/patch/patches.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_alignment.hpp"
#include "test_data.hpp"

using namespace mamm;
namespace fs = std::filesystem;

namespace {

const char* const kClips[] = {"005_01.bvh", "006_05.bvh", "007_03.bvh"};  // dance, dribble, walk

fs::path library_dir() { return test::shared_data() / "motion" / "cmu_cc_library"; }

pipeline::RunOptions fast_options() {
  pipeline::RunOptions o;
  o.align.stages = 3;  // a shorter schedule for CI's time
  o.align.rounds = 6;
  return o;
}

struct Library {
  std::vector<motion::Motion> motions;
  std::vector<std::string> names;
};

Library load_library() {
  Library l;
  for (const char* c : kClips) {
    l.names.push_back((library_dir() / c).string());
    l.motions.push_back(io::read_bvh(l.names.back()));
  }
  return l;
}

// A labels control of `pattern` at the working rate.
pipeline::PreparedControl labels(const std::string& pattern, const pipeline::RunOptions& o) {
  return pipeline::prepare_control(control::parse_labels(pattern, "labels", o.fps), o, "labels");
}

#define SKIP_WITHOUT_LIBRARY() \
  if (!fs::exists(library_dir() / kClips[0])) GTEST_SKIP() << "../shared/data not present"

}  // namespace

TEST(Library, ClipsAreConcatenatedEachPreparedOnItsOwn) {
  SKIP_WITHOUT_LIBRARY();
  const Library l = load_library();
  const pipeline::RunOptions o = fast_options();
  const pipeline::PreparedOriginal lib = pipeline::prepare_library(l.motions, l.names, o);
  ASSERT_EQ(lib.clips.size(), 3u);
  int at = 0;
  // The foot lock's ground is the lowest any clip's feet reach (the first clip's was lost once,
  // and with it every library's ground: -infinity, no ground pass).
  // Its stance top (the foot lock's "a foot on the floor") is the highest of the clips'.
  double ground = std::numeric_limits<double>::infinity();
  double top = -std::numeric_limits<double>::infinity();
  for (size_t c = 0; c < 3; ++c) {
    const pipeline::PreparedOriginal alone =
        pipeline::prepare_original(l.motions[c], o, l.names[c]);
    ASSERT_TRUE(std::isfinite(alone.swing.ground));
    ground = std::min(ground, alone.swing.ground);
    top = std::max(top, alone.swing.stance_top);
    const pipeline::OriginalClip& clip = lib.clips[c];
    EXPECT_EQ(clip.name, l.names[c]);
    EXPECT_EQ(clip.first, at);
    EXPECT_EQ(clip.frames, alone.frames());
    EXPECT_EQ(clip.trimmed, alone.trimmed);
    // Each clip's features are its own encoding (its own start heading and position), so the
    // block of X equals the clip prepared alone (the same up and forward axes here).
    EXPECT_LE((lib.X.middleRows(at, clip.frames) - alone.X).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(lib.contacts.middleRows(at, clip.frames), alone.contacts);
    EXPECT_EQ(lib.clip_of(at), static_cast<int>(c));
    EXPECT_EQ(lib.clip_of(at + clip.frames - 1), static_cast<int>(c));
    at += clip.frames;
  }
  EXPECT_EQ(lib.swing.ground, ground);
  EXPECT_EQ(lib.swing.stance_top, top);
  EXPECT_TRUE(std::isfinite(top));
  EXPECT_EQ(lib.frames(), at);
  EXPECT_EQ(lib.motion.frames(), at);
  EXPECT_EQ(lib.clip_frames(),
            (std::vector<int>{lib.clips[0].frames, lib.clips[1].frames, lib.clips[2].frames}));
}

TEST(Library, NoPlanColumnSpansAClipAndProvenanceStaysInside) {
  SKIP_WITHOUT_LIBRARY();
  const Library l = load_library();
  for (const align::Schedule schedule : {align::Schedule::Fast, align::Schedule::Exact}) {
    SCOPED_TRACE(schedule == align::Schedule::Fast ? "fast" : "exact");
    pipeline::RunOptions o = fast_options();
    o.align.schedule = schedule;
    if (schedule == align::Schedule::Exact) o.align.rounds = 3;
    const pipeline::PreparedOriginal lib = pipeline::prepare_library(l.motions, l.names, o);
    const pipeline::PreparedControl y = labels("a:40 b:40 c:40 a:40", o);
    const pipeline::Outcome out = pipeline::run_alignment(lib, y, o);
    ASSERT_TRUE(out.ok()) << out.result.message;
    const int p = o.align.patch;
    const Eigen::MatrixXd& plan = out.result.plan;
    ASSERT_EQ(plan.cols(), (patch::PatchSpec{p, false}.count(lib.frames())));
    // (a) every patch j covering a boundary (j < first <= j + p - 1) has no mass at all, and the
    // others carry the whole plan.
    double crossing = 0.0;
    for (size_t c = 1; c < lib.clips.size(); ++c) {
      const int g = lib.clips[c].first;
      for (int j = g - p + 1; j < g; ++j) crossing += plan.col(j).cwiseAbs().sum();
    }
    EXPECT_EQ(crossing, 0.0);
    EXPECT_NEAR(plan.sum(), 1.0, 1e-6);
    // (b) provenance: one entry per output frame, a valid clip and a frame inside it; the
    // shares sum to 1 and are each the mean of the frames' weights.
    const pipeline::Provenance& pv = out.provenance;
    ASSERT_EQ(pv.clip.size(), static_cast<size_t>(y.frames()));
    ASSERT_EQ(pv.frame.size(), static_cast<size_t>(y.frames()));
    for (int f = 0; f < y.frames(); ++f) {
      const int c = pv.clip[static_cast<size_t>(f)];
      ASSERT_GE(c, 0);
      ASSERT_LT(c, 3);
      EXPECT_GE(pv.frame[static_cast<size_t>(f)], 0);
      EXPECT_LT(pv.frame[static_cast<size_t>(f)], lib.clips[static_cast<size_t>(c)].frames);
      EXPECT_GT(pv.weight[static_cast<size_t>(f)], 0.3);  // the most of at least three
      EXPECT_LE(pv.weight[static_cast<size_t>(f)], 1.0 + 1e-9);
    }
    ASSERT_EQ(pv.share.size(), 3u);
    EXPECT_NEAR(pv.share[0] + pv.share[1] + pv.share[2], 1.0, 1e-12);
    // The output decodes on the library's skeleton at the control's length.
    EXPECT_EQ(out.output.frames(), y.frames());
    EXPECT_EQ(out.physical.flips, 0);
    // A warm re-alignment (the studio's edits) keeps the boundary patches out as well.
    const pipeline::PreparedControl edited = labels("a:40 b:50 c:30 a:40", o);
    align::WarmStart warm;
    warm.plan = plan;
    warm.control = y.y.values;
    const pipeline::Outcome again = pipeline::run_alignment(lib, edited, o, {}, {}, &warm);
    ASSERT_TRUE(again.ok()) << again.result.message;
    EXPECT_TRUE(again.result.warm_started) << again.result.warm_message;
    double crossing_again = 0.0;
    for (size_t c = 1; c < lib.clips.size(); ++c) {
      const int g = lib.clips[c].first;
      crossing_again += again.result.plan.middleCols(g - p + 1, p - 1).cwiseAbs().sum();
    }
    EXPECT_EQ(crossing_again, 0.0);
  }
}

// The target: distinct actions aligned to labels, each label drawn from one clip.
// Purity = over output frames, the share whose provenance clip is their label's majority clip.
TEST(Library, EachLabelDrawsFromOneClip) {
  SKIP_WITHOUT_LIBRARY();
  const Library l = load_library();
  const pipeline::RunOptions o;  // the default schedule, as `mamm align` runs it
  const pipeline::PreparedOriginal lib = pipeline::prepare_library(l.motions, l.names, o);
  const pipeline::PreparedControl y = labels("a:50 b:50 c:50 a:50 b:50 c:50", o);
  const pipeline::Outcome out = pipeline::run_alignment(lib, y, o);
  ASSERT_TRUE(out.ok()) << out.result.message;
  std::map<int, std::map<int, int>> counts;  // label dimension -> clip -> frames
  for (int f = 0; f < y.frames(); ++f) {
    Eigen::Index label = 0;
    y.y.values.row(f).maxCoeff(&label);
    ++counts[static_cast<int>(label)][out.provenance.clip[static_cast<size_t>(f)]];
  }
  int pure = 0;
  std::vector<int> majority;
  for (const auto& [label, by_clip] : counts) {
    int best = 0, clip = -1;
    for (const auto& [c, n] : by_clip) {
      if (n > best) best = n, clip = c;
    }
    pure += best;
    majority.push_back(clip);
  }
  const double purity = static_cast<double>(pure) / y.frames();
  std::printf("purity by clip %.3f (labels -> clips %d %d %d)\n", purity, majority[0], majority[1],
              majority[2]);
  EXPECT_GE(purity, 0.9);
  // Three actions for three labels: each label its own clip.
  ASSERT_EQ(majority.size(), 3u);
  EXPECT_TRUE(majority[0] != majority[1] && majority[1] != majority[2] &&
              majority[0] != majority[2]);
}

TEST(Library, KeyframeNamingAClipLandsInIt) {
  SKIP_WITHOUT_LIBRARY();
  const Library l = load_library();
  const pipeline::RunOptions o = fast_options();
  const pipeline::PreparedOriginal lib = pipeline::prepare_library(l.motions, l.names, o);
  const pipeline::PreparedControl y = labels("a:60 b:60", o);
  const control::KeyframeTiming t = y.keyframe_timing(lib, o.fps);
  // File frame 120 of the walk (60 fps) is its working frame 60 less its trim.
  const nlohmann::json k = {
      {"hard", {{{"output_frame", 90}, {"clip", "007_03.bvh"}, {"original_frame", 120}}}},
      {"negative", {{{"clip", 0}, {"original_frames", {200, 280}}}}}};
  const align::Constraints cons = control::keyframes_from_json(k, t);
  ASSERT_EQ(cons.hard.size(), 1u);
  const pipeline::OriginalClip& walk = lib.clips[2];
  EXPECT_EQ(cons.hard[0].frame, walk.first + 60 - walk.trimmed);
  EXPECT_EQ(cons.negative[0].first, 100 - lib.clips[0].trimmed);
  EXPECT_EQ(cons.negative[0].last, 140 - lib.clips[0].trimmed);
  const pipeline::Outcome out = pipeline::run_alignment(lib, y, o, cons);
  ASSERT_TRUE(out.ok()) << out.result.message;
  // Every frame of the keyframe's patch (output 85..95) is a copy of the walk's frames there:
  // provenance names exactly those, with all the weight, whatever the rows around it blend.
  for (int f = 85; f <= 95; ++f) {
    EXPECT_EQ(out.provenance.clip[f], 2) << f;
    EXPECT_EQ(out.provenance.frame[f], 60 - walk.trimmed + f - 90) << f;
    EXPECT_EQ(out.provenance.weight[f], 1.0) << f;
  }
  // The output frame is the walk's pose there: its features are the walk's frame.
  EXPECT_LE((out.result.output.row(90) - lib.X.row(cons.hard[0].frame)).cwiseAbs().maxCoeff(),
            1e-9);

  // Errors name the keyframe and the clip.
  auto message = [&](const nlohmann::json& j) {
    try {
      control::keyframes_from_json(j, t);
    } catch (const control::KeyframeError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({{"hard", {{{"output_frame", 5}, {"original_frame", 3}}}}}),
            "hard[0]: needs \"clip\": the original is a library of 3 clips (" + l.names[0] + ", " +
                l.names[1] + ", " + l.names[2] + "); name one by file name or 0-based index");
  EXPECT_EQ(
      message({{"hard", {{{"output_frame", 5}, {"clip", "nope.bvh"}, {"original_frame", 3}}}}}),
      "hard[0].clip: no clip \"nope.bvh\" in the library");
  EXPECT_EQ(message({{"hard", {{{"output_frame", 5}, {"clip", 3}, {"original_frame", 3}}}}}),
            "hard[0].clip: clip index 3 is outside 0..2");
  EXPECT_EQ(message({{"soft", {{{"output_frame", 5}, {"clip", 1}, {"original_frame", 100000}}}}}),
            "soft[0].original_frame: frame " + std::to_string(50000 - lib.clips[1].trimmed) +
                " at the working rate is outside clip \"" + l.names[1] + "\"'s frames 0.." +
                std::to_string(lib.clips[1].frames - 1));
}

TEST(Library, OneClipIsTheSingleOriginal) {
  const fs::path clip = test::repo_data() / "cmu_01_01_30fps.bvh";
  const pipeline::RunOptions o = fast_options();
  const motion::Motion m = io::read_bvh(clip.string());
  const pipeline::PreparedOriginal single = pipeline::prepare_original(m, o, clip.string());
  const pipeline::PreparedOriginal lib = pipeline::prepare_library({m}, {clip.string()}, o);
  EXPECT_FALSE(lib.library());
  EXPECT_TRUE(lib.clip_frames().empty());
  EXPECT_EQ(lib.X, single.X);
  const pipeline::PreparedControl y = labels("a:40 b:40 a:40", o);
  const pipeline::Outcome a = pipeline::run_alignment(single, y, o);
  // An explicit one-clip list in the constraints takes the same path bit for bit.
  align::Constraints one;
  one.clips = {single.frames()};
  const align::AlignResult b = align::align(single.X, y.y.values, o.align, one);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.result.plan, b.plan);
  EXPECT_EQ(a.result.output, b.output);
  // Two clips that are the same take split in two change the plan: the boundary's patches are out.
  align::Constraints two;
  two.clips = {single.frames() / 2, single.frames() - single.frames() / 2};
  const align::AlignResult c = align::align(single.X, y.y.values, o.align, two);
  ASSERT_TRUE(c.ok()) << c.message;
  const int g = two.clips[0];
  EXPECT_EQ(c.plan.middleCols(g - o.align.patch + 1, o.align.patch - 1).cwiseAbs().sum(), 0.0);
  EXPECT_GT(a.result.plan.middleCols(g - o.align.patch + 1, o.align.patch - 1).sum(), 0.0);
}

// The original's figures behind pops, flips and the foot-skate ratio leave out the step from one
// clip into the next: a library of one take twice measures as the take alone.
TEST(Library, OriginalFiguresSkipTheClipBoundary) {
  const fs::path clip = test::repo_data() / "cmu_01_01_30fps.bvh";
  const pipeline::RunOptions o = fast_options();
  const motion::Motion m = io::read_bvh(clip.string());
  const pipeline::PreparedOriginal single = pipeline::prepare_original(m, o, "a");
  const pipeline::PreparedOriginal twice = pipeline::prepare_library({m, m}, {"a", "b"}, o);
  const pipeline::PreparedControl y = labels("a:40 b:40 a:40", o);
  const pipeline::Outcome out = pipeline::run_alignment(single, y, o);
  ASSERT_TRUE(out.ok());
  const motion::UpAxis up = single.layout.up;
  const motion::PhysicalQuality a =
      motion::physical_quality(out.output, single.motion, single.feet, up);
  const motion::PhysicalQuality b = motion::physical_quality(out.output, twice.motion, twice.feet,
                                                             up, false, {0, single.frames()});
  EXPECT_NEAR(b.original_foot_skate, a.original_foot_skate, 1e-12);
  EXPECT_EQ(b.original_largest_turn_degrees, a.original_largest_turn_degrees);
  EXPECT_EQ(b.pops, a.pops);
  // Measured across the boundary, the jump back to the take's start would count as motion.
  const motion::PhysicalQuality c =
      motion::physical_quality(out.output, twice.motion, twice.feet, up);
  EXPECT_GT(c.original_foot_skate, a.original_foot_skate * 1.01);
}

TEST(Library, FolderExpandsToItsBvhFilesByName) {
  const fs::path dir = fs::path(testing::TempDir()) / "mamm_library_folder";
  fs::remove_all(dir);
  fs::create_directories(dir / "sub");
  for (const char* n : {"b.bvh", "a.BVH", "c.txt", "sub/d.bvh", "A2.bvh"})
    std::ofstream(dir / n) << "x";
  const std::vector<std::string> got =
      pipeline::expand_motion_paths({(dir / "b.bvh").string(), dir.string()});
  EXPECT_EQ(got, (std::vector<std::string>{(dir / "b.bvh").string(), (dir / "A2.bvh").string(),
                                           (dir / "a.BVH").string(), (dir / "b.bvh").string()}));
  // A path that is not a folder passes as given: reading it names it if it is missing.
  EXPECT_EQ(pipeline::expand_motion_paths({(dir / "none.bvh").string()}),
            std::vector<std::string>{(dir / "none.bvh").string()});
  fs::remove_all(dir / "sub");
  fs::create_directories(dir / "empty");
  try {
    pipeline::expand_motion_paths({(dir / "empty").string()});
    ADD_FAILURE() << "no error";
  } catch (const io::IoError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "empty").string() + ": the folder holds no .bvh file");
  }
  fs::remove_all(dir);
}

TEST(Library, SkeletonMismatchNamesFileAndJoint) {
  SKIP_WITHOUT_LIBRARY();
  Library l = load_library();
  l.motions.resize(2);
  l.names.resize(2);
  motion::Motion other = l.motions[1];
  const int j = 5;
  const std::string joint = other.skeleton.joints[j].name;
  std::swap(other.skeleton.joints[j].channels[0], other.skeleton.joints[j].channels[1]);
  l.motions.push_back(other);
  l.names.push_back("other.bvh");
  try {
    pipeline::prepare_library(l.motions, l.names, fast_options());
    ADD_FAILURE() << "no error";
  } catch (const io::IoError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind("other.bvh: not the same skeleton as " + l.names[0] + ": joint 5 '" + joint +
                          "' has channels ",
                      0),
              0u)
        << m;
  }
  other = l.motions[1];
  other.skeleton.joints[j].name = "Renamed";
  l.motions[2] = other;
  try {
    pipeline::prepare_library(l.motions, l.names, fast_options());
    ADD_FAILURE() << "no error";
  } catch (const io::IoError& e) {
    EXPECT_EQ(std::string(e.what()), "other.bvh: not the same skeleton as " + l.names[0] +
                                         ": joint 5 is 'Renamed' here, '" + joint + "' in " +
                                         l.names[0]);
  }
}
