// The library schedule (issue 19, item 2; docs/libraries.md, "The library schedule"): the
// selection is deterministic for any thread count, keeps inside clips, out of negative ranges and
// around keyframes, and stays near its budget; a run through pipeline::run_alignment on real CC
// takes with a budget that drops most frames gives a valid output whose hard keyframe is exact,
// whose provenance names real clips and frames, and whose §7 figures stay close to the dense
// run's; a labels control draws each label from one clip.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "mamm/align/library_select.hpp"
#include "mamm/control/load.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/pipeline/library_schedule.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_alignment.hpp"
#include "test_data.hpp"

using namespace mamm;
namespace fs = std::filesystem;

namespace {

fs::path library_dir() { return test::shared_data() / "motion" / "cmu_cc_library"; }

// Six takes (two each of dance, dribble, walk): 1,414 frames at 30 fps.
const char* const kTakes[] = {"005_04.bvh", "005_07.bvh", "006_10.bvh",
                              "006_12.bvh", "007_03.bvh", "007_05.bvh"};

#define SKIP_WITHOUT_LIBRARY() \
  if (!fs::exists(library_dir() / kTakes[0])) GTEST_SKIP() << "../shared/data not present"

pipeline::PreparedOriginal load(const std::vector<std::string>& takes,
                                const pipeline::RunOptions& o) {
  std::vector<motion::Motion> motions;
  std::vector<std::string> names;
  for (const std::string& t : takes) {
    names.push_back((library_dir() / t).string());
    motions.push_back(io::read_bvh(names.back()));
  }
  return pipeline::prepare_library(motions, names, o);
}

pipeline::PreparedOriginal six(const pipeline::RunOptions& o) {
  return load({std::begin(kTakes), std::end(kTakes)}, o);
}

pipeline::RunOptions short_options() {
  pipeline::RunOptions o;
  o.align.stages = 3;  // a shorter schedule for CI's time
  o.align.rounds = 6;
  return o;
}

// A sine of `period` frames over `frames` frames, as a one-dimensional control.
pipeline::PreparedControl sine(int frames, double period, const pipeline::RunOptions& o) {
  control::Sequence s;
  s.kind = "wave";
  s.fps = o.fps;
  s.values.resize(frames, 1);
  for (int f = 0; f < frames; ++f) s.values(f, 0) = std::sin(2.0 * M_PI * f / period);
  return pipeline::prepare_control(s, o, "sine");
}

}  // namespace

TEST(LibrarySchedule, SelectionIsDeterministicAndRespectsClipsNegativesAndKeyframes) {
  SKIP_WITHOUT_LIBRARY();
  const pipeline::RunOptions o = short_options();
  const pipeline::PreparedOriginal lib = six(o);
  const pipeline::PreparedControl y = sine(300, 60.0, o);
  const int p = o.align.patch;
  align::Constraints cons;
  cons.clips = lib.clip_frames();
  // A negative range across the second clip's middle, a hard and a soft keyframe in the last.
  const pipeline::OriginalClip& c1 = lib.clips[1];
  const pipeline::OriginalClip& c5 = lib.clips[5];
  cons.negative.push_back({c1.first + 40, c1.first + 140});
  cons.hard.push_back({150, c5.first + 60});
  align::SoftKeyframe soft;
  soft.control_frame = 40;
  soft.frame = c5.first + c5.frames - 3;  // near the clip's end: its patch clamps inside
  cons.soft.push_back(soft);

  align::SelectOptions sel;
  sel.budget = 300;
  sel.clusters = 64;
  sel.threads = 1;
  const align::Selection a = align::select_library(lib.X, y.y.values, o.align, cons, sel);
  sel.threads = 2;
  const align::Selection b = align::select_library(lib.X, y.y.values, o.align, cons, sel);
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (size_t s = 0; s < a.segments.size(); ++s) {
    EXPECT_EQ(a.segments[s].first, b.segments[s].first);
    EXPECT_EQ(a.segments[s].frames, b.segments[s].frames);
  }
  EXPECT_GT(a.candidates, 0);
  EXPECT_EQ(a.clusters, std::min(64, a.candidates / 4));
  // Near the budget (a member adds at most patch + 2 widen frames past it; growing short runs and
  // the keyframes' patches a few more), far below the library.
  EXPECT_GE(a.frames, sel.budget);
  EXPECT_LE(a.frames, sel.budget + 3 * p + 3 * (p + 1));
  EXPECT_LT(a.frames, lib.frames() / 3);
  int total = 0, last_end = -1;
  for (const align::Segment& s : a.segments) {
    SCOPED_TRACE(s.first);
    EXPECT_GT(s.first, last_end - 1);  // ascending, disjoint
    last_end = s.first + s.frames;
    EXPECT_GE(s.frames, p + 1);
    EXPECT_EQ(lib.clip_of(s.first), lib.clip_of(s.first + s.frames - 1));  // inside one clip
    for (const align::NegativeKeyframe& n : cons.negative) {
      EXPECT_TRUE(s.first + s.frames - 1 < n.first || s.first > n.last);
    }
    total += s.frames;
  }
  EXPECT_EQ(total, a.frames);
  // The keyframes' whole patches are kept (the soft one's clamps to the clip's end).
  for (int f = cons.hard[0].frame - p / 2; f <= cons.hard[0].frame + p / 2; ++f)
    EXPECT_GE(a.segment_of(f), 0) << f;
  for (int f = c5.first + c5.frames - p; f < c5.first + c5.frames; ++f)
    EXPECT_GE(a.segment_of(f), 0) << f;
  // A budget holding every usable frame keeps them all, with no clustering: the clips minus the
  // negative range.
  sel.budget = lib.frames();
  const align::Selection all = align::select_library(lib.X, y.y.values, o.align, cons, sel);
  EXPECT_EQ(all.candidates, 0);
  EXPECT_EQ(all.frames, lib.frames() - 101);
  EXPECT_EQ(all.segments.size(), lib.clips.size() + 1);
  // A keyframe inside a negative range cannot be honoured: a clear error.
  align::Constraints bad = cons;
  bad.hard[0].frame = c1.first + 50;
  sel.budget = 300;
  try {
    align::select_library(lib.X, y.y.values, o.align, bad, sel);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind(
            "hard keyframe 1: frame " + std::to_string(c1.first + 50) + " lies in a negative range",
            0),
        0u)
        << e.what();
  }
}

TEST(LibrarySchedule, RunOnASelectionIsValidExactAtKeyframesAndCloseToDense) {
  SKIP_WITHOUT_LIBRARY();
  pipeline::RunOptions o = short_options();
  const pipeline::PreparedOriginal lib = six(o);
  const pipeline::PreparedControl y = sine(450, 60.0, o);
  const pipeline::OriginalClip& walk = lib.clips[4];
  align::Constraints cons;
  cons.hard.push_back({200, walk.first + 80});

  const pipeline::Outcome dense = pipeline::run_alignment(lib, y, o, cons);
  ASSERT_TRUE(dense.ok()) << dense.result.message;
  EXPECT_FALSE(dense.library.used);

  o.align.schedule = align::Schedule::Library;
  o.align.library_budget = 500;
  const pipeline::Outcome out = pipeline::run_alignment(lib, y, o, cons);
  ASSERT_TRUE(out.ok()) << out.result.message;
  const pipeline::LibraryScheduleReport& r = out.library;
  EXPECT_TRUE(r.used);
  EXPECT_FALSE(r.automatic);
  EXPECT_EQ(r.library_frames, lib.frames());
  EXPECT_GE(r.frames, 500);
  EXPECT_LT(r.frames, lib.frames() / 2);  // the selection really drops frames
  EXPECT_GT(r.candidates, 0);
  EXPECT_NE(r.note.find("library schedule: kept " + std::to_string(r.frames) + " of " +
                        std::to_string(lib.frames()) + " frames"),
            std::string::npos)
      << r.note;
  EXPECT_EQ(out.output.frames(), y.frames());
  EXPECT_EQ(out.physical.flips, 0);
  // The plan's columns are the sub-library's patches; frame_of maps its frames to the library's.
  ASSERT_EQ(r.frame_of.size(), static_cast<size_t>(r.frames));
  EXPECT_EQ(out.result.plan.cols(), r.frames - o.align.patch + 1);
  for (size_t f = 1; f < r.frame_of.size(); ++f) EXPECT_GT(r.frame_of[f], r.frame_of[f - 1]);
  // The hard keyframe is exact: the output's features there are the walk's frame.
  EXPECT_LE((out.result.output.row(200) - lib.X.row(walk.first + 80)).cwiseAbs().maxCoeff(), 1e-9);
  // Provenance names real clips and frames inside them; at the keyframe, the walk's frame.
  const pipeline::Provenance& pv = out.provenance;
  ASSERT_EQ(pv.clip.size(), static_cast<size_t>(y.frames()));
  ASSERT_EQ(pv.share.size(), lib.clips.size());
  double shares = 0.0;
  for (const double s : pv.share) shares += s;
  EXPECT_NEAR(shares, 1.0, 1e-9);
  for (int f = 0; f < y.frames(); ++f) {
    const int c = pv.clip[static_cast<size_t>(f)];
    ASSERT_GE(c, 0);
    ASSERT_LT(c, static_cast<int>(lib.clips.size()));
    EXPECT_GE(pv.frame[static_cast<size_t>(f)], 0);
    EXPECT_LT(pv.frame[static_cast<size_t>(f)], lib.clips[static_cast<size_t>(c)].frames);
  }
  for (int f = 195; f <= 205; ++f) {
    EXPECT_EQ(pv.clip[static_cast<size_t>(f)], 4) << f;
    EXPECT_EQ(pv.frame[static_cast<size_t>(f)], 80 + f - 200) << f;
  }
  // §7 figures near the dense run's (docs/libraries.md has the measured differences), and the
  // clean-motion figures as good.
  std::printf(
      "dense: structure %.3f fidelity %.3f pops %d | library: structure %.3f fidelity %.3f "
      "pops %d, %d frames\n",
      dense.quality.structure, dense.quality.fidelity, dense.physical.pops, out.quality.structure,
      out.quality.fidelity, out.physical.pops, r.frames);
  EXPECT_GE(out.quality.structure, dense.quality.structure - 0.05);
  EXPECT_LE(out.quality.fidelity, dense.quality.fidelity * 1.5 + 0.05);
  EXPECT_LE(out.physical.pops, dense.physical.pops + 1);
  // A warm start (the studio's edits) is not taken: each run selects afresh, and says so.
  align::WarmStart warm;
  warm.plan = out.result.plan;
  const pipeline::Outcome again = pipeline::run_alignment(lib, y, o, cons, {}, &warm);
  ASSERT_TRUE(again.ok()) << again.result.message;
  EXPECT_FALSE(again.result.warm_started);
  EXPECT_EQ(again.result.warm_message,
            "full alignment: the library schedule selects afresh each run (no warm start)");
  EXPECT_EQ(again.result.output, out.result.output);  // the same selection, the same output
}

// The purity target under the library schedule: three distinct actions (dance,
// dribble, walk), a budget well below the library, labels drawn each from one clip.
TEST(LibrarySchedule, EachLabelDrawsFromOneClip) {
  SKIP_WITHOUT_LIBRARY();
  pipeline::RunOptions o;
  o.align.schedule = align::Schedule::Library;
  o.align.library_budget = 300;
  const pipeline::PreparedOriginal lib = load({"005_18.bvh", "006_12.bvh", "007_05.bvh"}, o);
  const pipeline::PreparedControl y = pipeline::prepare_control(
      control::parse_labels("a:50 b:50 c:50 a:50 b:50 c:50", "labels", o.fps), o, "labels");
  const pipeline::Outcome out = pipeline::run_alignment(lib, y, o);
  ASSERT_TRUE(out.ok()) << out.result.message;
  ASSERT_TRUE(out.library.used);
  EXPECT_LT(out.library.frames, lib.frames() / 2);
  std::map<int, std::map<int, int>> counts;  // label -> clip -> frames
  for (int f = 0; f < y.frames(); ++f) {
    Eigen::Index label = 0;
    y.y.values.row(f).maxCoeff(&label);
    ++counts[static_cast<int>(label)][out.provenance.clip[static_cast<size_t>(f)]];
  }
  int pure = 0;
  for (const auto& [label, by_clip] : counts) {
    int best = 0;
    for (const auto& [c, n] : by_clip) best = std::max(best, n);
    pure += best;
  }
  const double purity = static_cast<double>(pure) / y.frames();
  std::printf("purity by clip %.3f with %d of %d frames\n", purity, out.library.frames,
              lib.frames());
  EXPECT_GE(purity, 0.9);
}

TEST(LibrarySchedule, FastSwitchesAboveTheThresholdExactNever) {
  pipeline::RunOptions o;
  EXPECT_EQ(pipeline::effective_schedule(o, pipeline::kLibraryAutoFrames), align::Schedule::Fast);
  EXPECT_EQ(pipeline::effective_schedule(o, pipeline::kLibraryAutoFrames + 1),
            align::Schedule::Library);
  o.align.schedule = align::Schedule::Exact;
  EXPECT_EQ(pipeline::effective_schedule(o, 10 * pipeline::kLibraryAutoFrames),
            align::Schedule::Exact);
  o.align.schedule = align::Schedule::Library;
  EXPECT_EQ(pipeline::effective_schedule(o, 100), align::Schedule::Library);
  // The option table reads and prints the schedule and the budget.
  pipeline::set_option(o, "schedule", "library");
  pipeline::set_option(o, "library_budget", "2500");
  EXPECT_EQ(pipeline::options_json(o)["schedule"], "library");
  EXPECT_EQ(pipeline::options_json(o)["library_budget"], 2500);
  EXPECT_THROW(pipeline::set_option(o, "library_budget", "50"), pipeline::OptionError);
  EXPECT_THROW(pipeline::set_option(o, "schedule", "sparse"), pipeline::OptionError);
}

// A library of one take repeated (the 100,000- and 1,000,000-frame benchmarks link takes many
// times): most candidates have identical twins, k-means++ seeds more centroids than there are
// distinct patches, and the clusters left empty must not enter the coarse solve with mass 0.
TEST(LibrarySchedule, RepeatedTakesLeaveNoEmptyRepresentative) {
  const std::string clip = (test::repo_data() / "cmu_01_01_30fps.bvh").string();
  pipeline::RunOptions o = short_options();
  const motion::Motion m = io::read_bvh(clip);
  const pipeline::PreparedOriginal lib = pipeline::prepare_library(
      std::vector<motion::Motion>(8, m), std::vector<std::string>(8, clip), o);
  const pipeline::PreparedControl y = sine(300, 60.0, o);
  align::Constraints cons;
  cons.clips = lib.clip_frames();
  align::SelectOptions sel;
  sel.budget = 600;
  const align::Selection s = align::select_library(lib.X, y.y.values, o.align, cons, sel);
  const int distinct = (lib.clips[0].frames - o.align.patch) / sel.stride + 2;  // one take's starts
  EXPECT_GT(s.candidates, 4 * distinct);
  EXPECT_GE(s.clusters, 1);
  EXPECT_LE(s.clusters, distinct);
  EXPECT_GE(s.frames, sel.budget);
  // Through the pipeline too.
  o.align.schedule = align::Schedule::Library;
  o.align.library_budget = 600;
  const pipeline::Outcome out = pipeline::run_alignment(lib, y, o);
  ASSERT_TRUE(out.ok()) << out.result.message;
  EXPECT_EQ(out.output.frames(), y.frames());
}

// The selection can be stopped between its passes (at 100,000 frames it takes about 5 s before
// the dense alignment's first solve): by SelectOptions::keep_going, and through run_alignment by
// the progress callback that the CLI's Ctrl-C, the studio's cancel and a Python callback use.
TEST(LibrarySchedule, TheSelectionCanBeCancelledBetweenItsPasses) {
  SKIP_WITHOUT_LIBRARY();
  const pipeline::RunOptions o = short_options();
  const pipeline::PreparedOriginal lib = six(o);
  const pipeline::PreparedControl y = sine(300, 60.0, o);
  align::Constraints cons;
  cons.clips = lib.clip_frames();
  align::SelectOptions sel;
  sel.budget = 300;
  sel.clusters = 64;
  const align::Selection plain = align::select_library(lib.X, y.y.values, o.align, cons, sel);
  int asked = 0;
  sel.keep_going = [&asked] { return ++asked > 0; };
  const align::Selection counted = align::select_library(lib.X, y.y.values, o.align, cons, sel);
  // Asked after the principal coordinates, before the k-means, at each Lloyd round and each
  // coarse solve; asking changes nothing.
  EXPECT_EQ(asked, 2 + sel.kmeans_rounds + sel.coarse_solves);
  ASSERT_EQ(counted.segments.size(), plain.segments.size());
  for (size_t s = 0; s < plain.segments.size(); ++s) {
    EXPECT_EQ(counted.segments[s].first, plain.segments[s].first);
    EXPECT_EQ(counted.segments[s].frames, plain.segments[s].frames);
  }
  for (int stop = 1; stop <= asked; ++stop) {
    int n = 0;
    sel.keep_going = [&n, stop] { return ++n < stop; };
    EXPECT_THROW(align::select_library(lib.X, y.y.values, o.align, cons, sel),
                 align::SelectionCancelled)
        << "stopped at pass " << stop;
    EXPECT_EQ(n, stop);
  }
  // Through run_alignment: the first call of the progress callback comes from the selection, at
  // 0 %, and a false there ends the run as cancelled without a dense solve.
  pipeline::RunOptions lo = o;
  lo.align.schedule = align::Schedule::Library;
  lo.align.library_budget = 300;
  std::vector<align::Progress> calls;
  const pipeline::Outcome out =
      pipeline::run_alignment(lib, y, lo, {}, [&calls](const align::Progress& p) {
        calls.push_back(p);
        return false;
      });
  EXPECT_EQ(out.result.status, align::AlignStatus::Cancelled);
  EXPECT_EQ(out.result.message, "cancelled during the library selection");
  ASSERT_EQ(calls.size(), 1u);
  EXPECT_EQ(calls[0].fraction, 0.0);
  EXPECT_EQ(calls[0].stages, lo.align.stages);
  EXPECT_EQ(out.output.frames(), 0);
}
