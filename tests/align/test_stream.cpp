// align::Stream: control pushed in chunks, final frames pulled, against the offline align() of the
// same whole control on the bundled CMU walk (data/cmu_01_01_30fps.bvh, 30 fps).
#include <gtest/gtest.h>

#include "align_test_util.hpp"
#include "mamm/align/align.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/align/stream.hpp"
#include "mamm/motion/feet.hpp"
#include "mamm/motion/physical_quality.hpp"
#include "mamm/motion/stream_decode.hpp"

using namespace mamm;

namespace {

motion::Motion walk() {
  motion::Motion m =
      motion::resample(io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string()), 30.0);
  return motion::drop_leading(m, motion::leading_outliers(m));
}

struct Streamed {
  Eigen::MatrixXd output;       // every pulled frame, in order
  std::vector<int> emitted_at;  // control frames received when each frame was pulled
  std::vector<Eigen::MatrixXd> pulls;
};

// Streams Y in chunks of `chunk` rows (0: all at once), pulling after every push.
Streamed stream(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, int chunk,
                const align::StreamOptions& so = {}, const align::Constraints& c = {}) {
  align::Stream s(X, {}, so, c);
  EXPECT_TRUE(s.ok()) << s.message();
  Streamed run;
  run.output.resize(0, X.cols());
  auto take = [&] {
    Eigen::MatrixXd f = s.pull();
    if (f.rows() == 0) return;
    run.pulls.push_back(f);
    const Eigen::Index r = run.output.rows();
    run.output.conservativeResize(r + f.rows(), Eigen::NoChange);
    run.output.bottomRows(f.rows()) = f;
    for (Eigen::Index i = 0; i < f.rows(); ++i) run.emitted_at.push_back(s.received());
  };
  const int step = chunk > 0 ? chunk : static_cast<int>(Y.rows());
  for (int at = 0; at < Y.rows(); at += step) {
    const int n = std::min<int>(step, static_cast<int>(Y.rows()) - at);
    EXPECT_EQ(s.push(Y.middleRows(at, n)), align::AlignStatus::Success) << s.message();
    take();
  }
  EXPECT_EQ(s.finish(), align::AlignStatus::Success) << s.message();
  take();
  EXPECT_EQ(s.emitted(), Y.rows());
  return run;
}

}  // namespace

TEST(Stream, ChunkingDoesNotChangeTheOutputBytesAndPulledFramesNeverChange) {
  const Eigen::MatrixXd X = test::features(walk());
  const Eigen::MatrixXd Y = test::sine(200, 50.0);
  const Streamed one = stream(X, Y, 1);
  const Streamed seven = stream(X, Y, 7);
  const Streamed all = stream(X, Y, 0);
  ASSERT_EQ(one.output.rows(), 200);
  ASSERT_EQ(one.output.cols(), X.cols());
  EXPECT_TRUE(one.output == seven.output);
  EXPECT_TRUE(one.output == all.output);
  // Finality: each pull, taken while the stream went on, is the same frames of the final output.
  int at = 0;
  for (const Eigen::MatrixXd& p : one.pulls) {
    EXPECT_TRUE(p == all.output.middleRows(at, p.rows())) << "pull at frame " << at;
    at += static_cast<int>(p.rows());
  }
  EXPECT_GT(one.pulls.size(), 30u);  // frames left a few at a time, not all at the end
}

TEST(Stream, EveryFrameIsFinalNoLaterThanTheLookaheadAfterItsControl) {
  const Eigen::MatrixXd X = test::features(walk());
  const Eigen::MatrixXd Y = test::sine(200, 50.0);
  for (const auto& [lookahead, hop] : {std::pair{15, 5}, std::pair{20, 1}, std::pair{12, 12}}) {
    align::StreamOptions so;
    so.lookahead = lookahead;
    so.hop = hop;
    const Streamed run = stream(X, Y, 1, so);
    int worst = 0;
    // Frames before the stream's end: frame f is pulled once f + 1 + lookahead frames arrived.
    for (int f = 0; f + 1 + lookahead <= 200; ++f) {
      EXPECT_LE(run.emitted_at[static_cast<size_t>(f)], f + 1 + lookahead) << "frame " << f;
      worst = std::max(worst, run.emitted_at[static_cast<size_t>(f)] - (f + 1));
    }
    // The bound is met, not far beaten (the solve really sees lookahead - hop + 1 frames ahead).
    EXPECT_GE(worst, lookahead - hop + 1) << lookahead << "/" << hop;
  }
}

TEST(Stream, QualityIsCloseToTheOfflineAlignmentOfTheWholeControl) {
  const motion::Motion m = walk();
  const Eigen::MatrixXd X = test::features(m);
  for (const double period : {40.0, 60.0}) {
    const Eigen::MatrixXd Y = test::sine(300, period);
    const align::AlignResult offline = align::align(X, Y);
    ASSERT_TRUE(offline.ok()) << offline.message;
    const Streamed run = stream(X, Y, 4);
    const align::Quality qo = align::quality(X, offline.output, Y, 11, false);
    const align::Quality qs = align::quality(X, run.output, Y, 11, false);
    EXPECT_GE(qs.structure, 0.9 * qo.structure) << period << ": offline " << qo.structure;
    EXPECT_LE(qs.fidelity, 1.1 * qo.fidelity) << period << ": offline " << qo.fidelity;
    std::cout << "period " << period << ": structure " << qs.structure << " (offline "
              << qo.structure << "), fidelity " << qs.fidelity << " (offline " << qo.fidelity
              << ")\n";
    const double p = align::dominant_period(run.output.leftCols(4));
    EXPECT_NEAR(p, period, 0.1 * period)
        << "offline period " << align::dominant_period(offline.output.leftCols(4));
  }
}

TEST(Stream, DecodedChunkByChunkItIsTheWholeDecodeWithoutPopsAtSeams) {
  const motion::Motion m = walk();
  const motion::FeatureLayout layout = motion::feature_layout(m);
  const Eigen::MatrixXd X = motion::encode(m, layout);
  const Eigen::MatrixXd Y = test::sine(240, 45.0);
  const Streamed run = stream(X, Y, 3);
  motion::StreamDecoder dec(layout, m);
  Eigen::MatrixXd translations(0, 3 * m.joints());
  std::vector<Eigen::Quaterniond> rotations;
  for (const Eigen::MatrixXd& p : run.pulls) {
    const motion::Motion part = dec.decode(p);
    ASSERT_EQ(part.frames(), p.rows());
    const Eigen::Index r = translations.rows();
    translations.conservativeResize(r + part.frames(), Eigen::NoChange);
    translations.bottomRows(part.frames()) = part.translations;
    rotations.insert(rotations.end(), part.rotations.begin(), part.rotations.end());
  }
  const motion::Motion whole = motion::decode(run.output, layout, m);
  ASSERT_EQ(translations.rows(), whole.frames());
  EXPECT_LE((translations - whole.translations).cwiseAbs().maxCoeff(), 1e-9);
  for (size_t i = 0; i < rotations.size(); ++i)
    ASSERT_LE(rotations[i].angularDistance(whole.rotations[i]), 1e-9) << i;
  const motion::Feet feet = motion::find_feet(m.skeleton, layout.up);
  const motion::PhysicalQuality pq = motion::physical_quality(whole, m, feet, layout.up);
  const align::AlignResult offline = align::align(X, Y);
  ASSERT_TRUE(offline.ok());
  const motion::PhysicalQuality po =
      motion::physical_quality(motion::decode(offline.output, layout, m), m, feet, layout.up);
  EXPECT_EQ(pq.pops, 0) << "offline: " << po.pops;
  EXPECT_EQ(pq.flips, 0) << "offline: " << po.flips;
}

TEST(Stream, NegativeRangeIsNeverUsedAndHardKeyframeIsPinned) {
  Eigen::MatrixXd X = test::features(walk());
  // Frames 0..150 lifted far up: any of their weight in a blend would lift the output.
  X.topRows(151).col(0).array() += 50.0;
  const double highest_allowed = X.bottomRows(X.rows() - 151).col(0).maxCoeff();
  const Eigen::MatrixXd Y = test::sine(200, 50.0);
  align::Constraints c;
  c.negative.push_back({0, 150});
  c.hard.push_back({120, 250});
  align::Stream s(X, {}, {}, c);
  ASSERT_TRUE(s.ok()) << s.message();
  ASSERT_EQ(s.push(Y), align::AlignStatus::Success) << s.message();
  ASSERT_EQ(s.finish(), align::AlignStatus::Success) << s.message();
  const Eigen::MatrixXd out = s.pull();
  ASSERT_EQ(out.rows(), 200);
  EXPECT_LE(out.col(0).maxCoeff(), highest_allowed + 1e-9);
  // The hard keyframe's patch (control frames 115..125) is the original's frames 245..255.
  EXPECT_LE((out.middleRows(115, 11) - X.middleRows(245, 11)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Stream, SoftKeyframeDrawsItsPoseWhereTheControlIsLikeItsSampleAndPushesItAwayElsewhere) {
  const Eigen::MatrixXd X = test::features(walk());
  const Eigen::MatrixXd Y = test::sine(300, 40.0);  // troughs at frames 30 + 40 k
  const int keyed = 70;
  // The summed distance of output frames t-3..t+3 to the keyed original frame.
  auto near = [&](const Eigen::MatrixXd& out, int t) {
    double d = 0;
    for (int f = t - 3; f <= t + 3; ++f) d += (out.row(f) - X.row(keyed)).norm();
    return d;
  };
  const Streamed plain = stream(X, Y, 4);
  align::Constraints by_frame, by_value, never;
  by_frame.soft.push_back({30, Eigen::VectorXd(), keyed, 1.0});  // the first trough
  by_value.soft.push_back({-1, Eigen::VectorXd::Constant(1, -1.0), keyed, 1.0});  // its value
  never.soft.push_back({400, Eigen::VectorXd(), keyed, 1.0});  // after the stream's end
  for (const align::Constraints* c : {&by_frame, &by_value}) {
    const Streamed k = stream(X, Y, 4, {}, *c);
    // Every trough, also those long after the keyed frame left the 120-frame window, is near the
    // keyed pose (2.1x to 3.3x nearer than without the key here; offline 2.6x to 2.9x); every
    // crest is pushed away from it (the paper's negative keyframes: 2.1x to 2.6x farther).
    for (int t = 30; t < 290; t += 40) {
      EXPECT_LT(near(k.output, t), 0.6 * near(plain.output, t)) << "trough " << t;
      EXPECT_GT(near(k.output, t + 20), 1.5 * near(plain.output, t + 20)) << "crest " << t + 20;
    }
    EXPECT_TRUE(stream(X, Y, 1, {}, *c).output == k.output);  // any chunking, the same frames
  }
  // A keyframe whose control frame never arrives never acts.
  EXPECT_TRUE(stream(X, Y, 4, {}, never).output == plain.output);
}

TEST(Stream, CarriedValuesAreBlendedWithTheFeaturesPlan) {
  // Carrying some of X's own columns must give exactly those columns of the pulled frames: the
  // same plan rows, the same blend, the hard keyframe's pin included, for any chunking.
  const Eigen::MatrixXd X = test::features(walk());
  const Eigen::MatrixXd values = X.leftCols(4);
  const Eigen::MatrixXd Y = test::sine(200, 50.0);
  align::Constraints c;
  c.hard.push_back({120, 250});
  for (const int chunk : {1, 9, 200}) {
    SCOPED_TRACE(chunk);
    align::Stream s(X, {}, {}, c);
    s.carry(values);
    ASSERT_TRUE(s.ok()) << s.message();
    Eigen::MatrixXd out(0, X.cols()), carried(0, values.cols());
    auto take = [&] {
      const Eigen::MatrixXd f = s.pull();
      const Eigen::MatrixXd v = s.pull_carried();
      ASSERT_EQ(v.rows(), f.rows());
      out.conservativeResize(out.rows() + f.rows(), Eigen::NoChange);
      out.bottomRows(f.rows()) = f;
      carried.conservativeResize(carried.rows() + v.rows(), Eigen::NoChange);
      carried.bottomRows(v.rows()) = v;
    };
    for (int at = 0; at < 200; at += chunk) {
      ASSERT_EQ(s.push(Y.middleRows(at, std::min(chunk, 200 - at))), align::AlignStatus::Success);
      take();
    }
    ASSERT_EQ(s.finish(), align::AlignStatus::Success);
    take();
    ASSERT_EQ(carried.rows(), 200);
    EXPECT_LE((carried - out.leftCols(4)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_TRUE(carried.middleRows(115, 11) == values.middleRows(245, 11));
  }
  // Misuse fails the stream with a message.
  align::Stream late(X);
  ASSERT_EQ(late.push(Y.topRows(3)), align::AlignStatus::Success);
  late.carry(values);
  EXPECT_EQ(late.message(), "carry() after the first push()");
  align::Stream rows(X);
  rows.carry(values.topRows(10));
  EXPECT_EQ(rows.status(), align::AlignStatus::InvalidInput);
  EXPECT_NE(rows.message().find("the carried values have 10 rows"), std::string::npos);
}

TEST(Stream, BadInputFailsWithAMessageAndStaysFailed) {
  const Eigen::MatrixXd X = test::features(walk());
  {
    align::StreamOptions so;
    so.hop = 20;  // above the lookahead 15
    align::Stream s(X, {}, so);
    EXPECT_EQ(s.status(), align::AlignStatus::InvalidInput);
    EXPECT_NE(s.message().find("hop must be from 1 to the lookahead 15"), std::string::npos)
        << s.message();
  }
  {
    align::Stream s(X);
    ASSERT_EQ(s.push(Eigen::MatrixXd::Zero(3, 2)), align::AlignStatus::Success);
    EXPECT_EQ(s.push(Eigen::MatrixXd::Zero(1, 3)), align::AlignStatus::InvalidInput);
    EXPECT_EQ(s.message(), "control frame 3 has 3 values, expected 2");
    EXPECT_EQ(s.push(Eigen::MatrixXd::Zero(1, 2)), align::AlignStatus::InvalidInput);
  }
  {
    align::Stream s(X);
    Eigen::MatrixXd y = Eigen::MatrixXd::Zero(4, 1);
    y(2, 0) = std::nan("");
    EXPECT_EQ(s.push(y), align::AlignStatus::InvalidInput);
    EXPECT_EQ(s.message(), "control frame 2 contains NaN or infinity");
  }
  {
    // A hard keyframe whose patch a negative range masks fails at once, not at its step.
    align::Constraints c;
    c.negative.push_back({0, 150});
    c.hard.push_back({120, 155});  // its patch starts at 150
    align::Stream s(X, {}, {}, c);
    EXPECT_EQ(s.status(), align::AlignStatus::InvalidInput);
    EXPECT_EQ(s.message(),
              "hard keyframe 1: original frame 155 is within half a patch (5 frames) of a "
              "negative keyframe's range");
    c.hard[0].frame = 156;  // its patch starts after the range
    EXPECT_TRUE(align::Stream(X, {}, {}, c).ok());
  }
  {
    align::Stream s(X);
    ASSERT_EQ(s.push(test::sine(8, 10.0)), align::AlignStatus::Success);
    EXPECT_EQ(s.finish(), align::AlignStatus::InvalidInput);
    EXPECT_EQ(s.message(), "the stream has 8 control frames, fewer than two patches of 11");
    EXPECT_EQ(s.pull().rows(), 0);
  }
  {
    align::Constraints c;
    c.soft.push_back({});
    align::Stream s(X, {}, {}, c);
    EXPECT_EQ(s.status(), align::AlignStatus::InvalidInput);
    EXPECT_EQ(s.message(),
              "soft keyframe 1: needs a control frame (>= 0) or a control value of finite "
              "numbers (got 0 numbers)");
    c.soft[0] = {-1, Eigen::VectorXd::Zero(3), 20, 1.0};  // a 3-D value for a 2-D control
    align::Stream v(X, {}, {}, c);
    ASSERT_TRUE(v.ok()) << v.message();
    EXPECT_EQ(v.push(Eigen::MatrixXd::Zero(4, 2)), align::AlignStatus::InvalidInput);
    EXPECT_EQ(v.message(), "soft keyframe 1: its control value has 3 values, the control 2");
    c.soft[0] = {10, Eigen::VectorXd(), 20, 0.0};
    EXPECT_EQ(align::Stream(X, {}, {}, c).message(), "soft keyframe 1: weight must be > 0");
    c.soft[0] = {10, Eigen::VectorXd(), 5000, 1.0};
    EXPECT_EQ(align::Stream(X, {}, {}, c).message(),
              "soft keyframe 1: frame 5000 is outside the original's frames 0.." +
                  std::to_string(X.rows() - 1));
    // The hard keyframes' rules are align()'s too, and a stream's control patch must start in it.
    align::Constraints h;
    h.hard = {{2, 10}};
    EXPECT_EQ(align::Stream(X, {}, {}, h).message(),
              "hard keyframe 1: control frame 2 is less than half a patch (5 frames) in");
    h.hard = {{20, 10}, {20, 30}};
    EXPECT_EQ(align::Stream(X, {}, {}, h).message(),
              "hard keyframe 2: control frame already keyed by hard keyframe 1");
  }
}
