// Sketch controls: timing, smoothing, pen lifts, SVG paths, normalisation and error texts.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>

#include "control_test_util.hpp"
#include "mamm/control/load.hpp"
#include "mamm/control/sketch.hpp"
#include "mamm/control/sketch_stream.hpp"

using namespace mamm;
using test::io_error_of;
using test::TempDir;

namespace {
Eigen::VectorXd speed(const Eigen::MatrixXd& v) {
  return (v.bottomRows(v.rows() - 1) - v.topRows(v.rows() - 1)).rowwise().norm();
}
double curvature_variance(const Eigen::MatrixXd& v) {
  std::vector<double> k;
  for (Eigen::Index i = 1; i + 1 < v.rows(); ++i) {
    const Eigen::Vector2d a = v.row(i) - v.row(i - 1), b = v.row(i + 1) - v.row(i);
    k.push_back(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b)));
  }
  double m = 0, s = 0;
  for (double x : k) m += x;
  m /= static_cast<double>(k.size());
  for (double x : k) s += (x - m) * (x - m);
  return s / static_cast<double>(k.size());
}
}  // namespace

TEST(ControlSketch, TimestampsAreHonoured) {
  // A straight stroke drawn slowly for 2 s (1 unit/s), then fast for 1 s (6 units/s).
  std::ostringstream json;
  json << "{\"points\": [";
  for (int i = 0; i <= 20; ++i)
    json << (i ? "," : "") << "[" << i * 0.1 << ", 0, " << i * 0.1 << "]";
  for (int i = 1; i <= 10; ++i) json << ",[" << 2.0 + i * 0.6 << ", 0, " << 2.0 + i * 0.1 << "]";
  json << "]}";
  const TempDir dir;
  control::SketchOptions o;
  o.sigma = 0;
  const control::Sequence s = control::load_sketch(dir.write("s.json", json.str()), o);
  EXPECT_EQ(s.kind, "sketch");
  EXPECT_EQ(s.frames(), 91);  // 3 s at 30 fps
  const Eigen::VectorXd v = speed(s.values);
  // Speed (normalised units per frame) jumps by 6x at t = 2 s = frame 60.
  EXPECT_NEAR(v.segment(5, 50).mean() * 6.0, v.segment(62, 25).mean(), 1e-9);
  EXPECT_NEAR(v[58], v[10], 1e-9);
  EXPECT_NEAR(v[61], v[70], 1e-9);
}

TEST(ControlSketch, UntimedPointsUseThePointRate) {
  const TempDir dir;
  control::SketchOptions o;
  o.point_rate = 10;  // 11 points over 1 s
  o.sigma = 0;
  const control::Sequence s = control::load_sketch(
      dir.write("s.csv", "x,y\n0,0\n1,0\n2,0\n3,0\n4,0\n5,0\n6,0\n7,0\n8,0\n9,0\n10,0\n"), o);
  EXPECT_EQ(s.frames(), 31);
  // Centred on its mean and scaled to a unit largest radius: x runs from -1 to 1.
  EXPECT_NEAR(s.values(0, 0), -1.0, 1e-12);
  EXPECT_NEAR(s.values(30, 0), 1.0, 1e-12);
  EXPECT_NEAR(s.values(15, 0), 0.0, 1e-12);
  // The map from canvas to control is recorded for soft keyframes.
  EXPECT_NEAR((10.0 - s.offset[0]) * s.scale, 1.0, 1e-12);
}

TEST(ControlSketch, SmoothingReducesCurvatureVarianceOfANoisyCircle) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<control::Stroke> strokes(1, control::Stroke(200, 3));
  for (int i = 0; i < 200; ++i) {
    const double a = 2 * M_PI * i / 200.0;
    strokes[0].row(i) << std::cos(a) + noise(rng), std::sin(a) + noise(rng), i / 60.0;
  }
  control::SketchOptions raw, smooth;
  raw.sigma = 0;
  smooth.sigma = 2;
  const double before = curvature_variance(control::sketch_to_sequence(strokes, raw).values);
  const double after = curvature_variance(control::sketch_to_sequence(strokes, smooth).values);
  EXPECT_LT(after, 0.25 * before);
}

TEST(ControlSketch, PenLiftsJoinStrokesAcrossTheirTimeGap) {
  // Stroke 1 ends at (1, 0) at t = 1 s; stroke 2 starts at (1, 1) at t = 2 s: during the 1 s
  // gap the position moves in a straight line.
  const TempDir dir;
  control::SketchOptions o;
  o.sigma = 0;
  const control::Sequence s = control::load_sketch(
      dir.write("s.json", R"({"strokes": [[[0,0,0],[1,0,1]], [[1,1,2],[0,1,3]]]})"), o);
  ASSERT_EQ(s.frames(), 91);
  const Eigen::RowVector2d mid = s.values.row(45) / s.scale + s.offset;  // t = 1.5 s
  EXPECT_NEAR(mid.x(), 1.0, 1e-9);
  EXPECT_NEAR(mid.y(), 0.5, 1e-9);
  // CSV: a blank line separates strokes.
  const auto strokes = control::read_sketch(dir.write("s.csv", "0,0\n1,0\n\n1,1\n0,1\n"));
  EXPECT_EQ(strokes.size(), 2u);
}

TEST(ControlSketch, SvgPathAndPolyline) {
  const TempDir dir;
  const std::string path =
      dir.write("p.svg",
                "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\">\n"
                "  <path fill=\"none\" d=\"M 10 10 L 110 10 l 0 100 H 10 Z M 200,200 c 10,0 20,10 "
                "20,20\"/>\n</svg>\n");
  const auto strokes = control::read_sketch(path);
  ASSERT_EQ(strokes.size(), 2u);
  EXPECT_EQ(strokes[0].rows(), 5);  // M L l H Z
  EXPECT_EQ(strokes[0].row(2).head<2>(), Eigen::RowVector2d(110, 110));
  EXPECT_EQ(strokes[0].row(4).head<2>(), Eigen::RowVector2d(10, 10));
  EXPECT_EQ(strokes[1].rows(), 17);  // M + 16 curve samples
  EXPECT_NEAR(strokes[1](16, 0), 220, 1e-12);
  EXPECT_NEAR(strokes[1](16, 1), 220, 1e-12);
  control::SketchOptions o;
  o.svg_seconds = 4;
  EXPECT_EQ(control::load_sketch(path, o).frames(), 121);  // constant speed over 4 s
  const auto poly =
      control::read_sketch(dir.write("q.svg", "<svg><polyline points=\"0,0 5,5 10,0\"/></svg>"));
  ASSERT_EQ(poly.size(), 1u);
  EXPECT_EQ(poly[0].rows(), 3);
}

TEST(ControlSketch, ErrorsNameTheLineFieldOrCommand) {
  const TempDir dir;
  const std::string a = dir.write("a.json", "{\"points\": [[0, 0, 0], [1, 2], [3]]}");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(a); }),
            a + ": points[2]: expected [x, y] or [x, y, t]");
  const std::string b = dir.write("b.json", "{\"points\": [[0, 0, 0], [1, 0, 0.5], [2, 0, 0.25]]}");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(b); }),
            b + ": stroke 1 point 3: time 0.250000 s goes back (previous 0.500000 s)");
  const std::string c = dir.write("c.json", "{\"points\": [[0, 0, 0], [1, 0]]}");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(c); }),
            c + ": stroke 1 point 2: either every point has a time t or none does");
  const std::string d = dir.write("d.json", "{\n \"points\": [[0, 0],\n [1, 0]\n");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(d); }),
            d + ":3: invalid JSON (expected {\"points\": [[x, y, t], ...]})");
  const std::string e = dir.write("e.json", "{\"curve\": []}");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(e); }),
            e + ": expected a field \"points\" or \"strokes\"");
  const std::string f = dir.write("f.csv", "x,y\n0,0\n1,zero\n");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(f); }),
            f + ":3: value 2 ('zero') is not a finite number");
  const std::string g = dir.write("g.csv", "0,0\n1,1,1,1\n");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(g); }),
            g + ":2: expected x,y or x,y,t, found 4 values");
  const std::string h = dir.write("h.svg", "<svg>\n<path d=\"M 0 0 A 5 5 0 0 1 10 10\"/>\n</svg>");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(h); }),
            h + ":2: path d: unsupported command 'A' at character 6 (supported: M L H V C Q Z)");
  const std::string i = dir.write("i.svg", "<svg><rect width=\"3\"/></svg>");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(i); }),
            i + ": no <path d=\"...\"> or <polyline points=\"...\"> element");
  const std::string j = dir.write("j.svg", "<svg><path d=\"M 0 0 L 5\"/></svg>");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(j); }),
            j + ":1: path d: command 'L' expects a number at character 9");
  const std::string k = dir.write("k.csv", "# nothing\n");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(k); }), k + ": no points");
}

TEST(ControlSketch, KindIsInferredFromContent) {
  const TempDir dir;
  EXPECT_EQ(control::infer_kind(dir.write("a.json", "{\"points\": [[0,0],[1,1]]}")),
            control::Kind::Sketch);
  EXPECT_EQ(control::infer_kind(dir.write("b.json", "{\"values\": [0, 1]}")), control::Kind::Wave);
  EXPECT_EQ(control::infer_kind(dir.write("c.svg", "<svg/>")), control::Kind::Sketch);
  EXPECT_EQ(control::parse_kind("sketch"), control::Kind::Sketch);
}

TEST(ControlSketch, HugeTimeSpansHitTheLimitNotACast) {
  // Found by fuzzing: a time span beyond the int range was undefined behaviour before the check.
  const TempDir dir;
  const std::string p = dir.write("h.json", "{\"points\": [[0, 0, 0], [1, 1, 1e308]]}");
  EXPECT_EQ(io_error_of([&] { control::load_sketch(p, {}); }),
            p + ": the sketch lasts more than the control limit of 1000000 frames");
}

TEST(ControlSketch, CoordinatesNearTheTopOfTheRangeStayFinite) {
  // Found by fuzzing: y = 1e308 next to 0 overflowed the mean and the radius to infinity (a NaN
  // control). The curve is the same as in reasonable units; offset and scale stay in the file's.
  const TempDir dir;
  // The same curve in small integers, and times 2^1020 (exact in double; 2^1020 ~ 1.1e307).
  const double big = std::ldexp(1.0, 1020);
  const int xy[4][2] = {{0, 8}, {0, 0}, {5, -8}, {6, 2}};
  const double t[4] = {0, 0.2, 1.5, 12};
  std::ostringstream hs, ss;
  hs.precision(17);
  hs << "x,y,t\n";
  ss << "x,y,t\n";
  for (int i = 0; i < 4; ++i) {
    hs << xy[i][0] * big << "," << xy[i][1] * big << "," << t[i] << "\n";
    ss << xy[i][0] << "," << xy[i][1] << "," << t[i] << "\n";
  }
  const std::string huge = dir.write("h.csv", hs.str());
  const std::string small = dir.write("s.csv", ss.str());
  const control::Sequence h = control::load_sketch(huge, {});
  const control::Sequence r = control::load_sketch(small, {});
  ASSERT_TRUE(h.values.allFinite());
  ASSERT_EQ(h.frames(), r.frames());
  EXPECT_LT((h.values - r.values).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(std::isfinite(h.scale) && h.scale > 0);
  EXPECT_TRUE(h.offset.allFinite());
  // Offset and scale in the file's units: the small curve's, times and divided by 2^1020.
  EXPECT_LT((h.offset / big - r.offset).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(h.scale * big, r.scale, 1e-12 * r.scale);
}

TEST(ControlSketch, EmptyStrokesAreSkipped) {
  // Found by fuzzing: an empty first stroke was read out of bounds.
  const TempDir dir;
  const auto strokes =
      control::read_sketch(dir.write("e.json", R"({"strokes": [[], [[0,0,0],[1,1,1]]]})"));
  ASSERT_EQ(strokes.size(), 1u);
  EXPECT_EQ(strokes[0].rows(), 2);
  const std::string only_empty = dir.write("o.json", R"({"strokes": [[], []]})");
  EXPECT_EQ(io_error_of([&] { control::read_sketch(only_empty); }), only_empty + ": no points");
}

TEST(SketchStream, FramesAreThePenAtFixedTimesFinalOnceAPointReachesThem) {
  // Points at 0, 0.25 and 1 s (10 fps): frame k is the pen at k / 10 s, linear between the
  // points around it, made final by the first point at or after that time.
  control::SketchStream pen(10.0);
  const Eigen::MatrixXd a = pen.add(0.0, 0.0, 0.0);  // frame 0 only
  ASSERT_EQ(a.rows(), 1);
  EXPECT_EQ(a.row(0), Eigen::RowVector2d(0.0, 0.0));
  const Eigen::MatrixXd b = pen.add(2.5, -5.0, 0.25);  // frames 1 and 2 (0.1 s, 0.2 s)
  ASSERT_EQ(b.rows(), 2);
  EXPECT_NEAR(b(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(b(0, 1), -2.0, 1e-12);
  EXPECT_NEAR(b(1, 0), 2.0, 1e-12);
  const Eigen::MatrixXd c = pen.add(2.5, 2.5, 1.0);  // frames 3..10
  ASSERT_EQ(c.rows(), 8);
  EXPECT_NEAR(c(0, 1), -5.0 + 7.5 * (0.3 - 0.25) / 0.75, 1e-12);
  EXPECT_EQ(c.row(7), Eigen::RowVector2d(2.5, 2.5));
  EXPECT_EQ(pen.frames(), 11);
  EXPECT_DOUBLE_EQ(pen.start_time(), 0.0);
  EXPECT_DOUBLE_EQ(pen.last_time(), 1.0);
  // A held pen (the same time again) makes no frame; a later point continues from it.
  EXPECT_EQ(pen.add(3.0, 3.0, 1.0).rows(), 0);
  EXPECT_EQ(pen.add(3.0, 3.0, 1.1).rows(), 1);
}
