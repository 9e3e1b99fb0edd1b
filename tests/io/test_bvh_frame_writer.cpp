// io::BvhFrameWriter (mamm stream's output): a BVH written piece by piece is format_bvh's text.
#include <gtest/gtest.h>

#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "test_data.hpp"

using namespace mamm;

namespace {

motion::Motion frames(const motion::Motion& m, int first, int count) {
  motion::Motion p = m;
  p.translations = m.translations.middleRows(first, count);
  const auto j = static_cast<std::ptrdiff_t>(m.joints());
  p.rotations.assign(m.rotations.begin() + first * j, m.rotations.begin() + (first + count) * j);
  return p;
}

}  // namespace

TEST(BvhFrameWriter, PiecesTogetherAreTheWholeFilesText) {
  // 01_01 turns around: Euler angles cross +-180 degrees, so a piece that chose its angles afresh
  // would differ from the whole file's continuous ones.
  const motion::Motion m = io::read_bvh((test::repo_data() / "cmu_01_01_30fps.bvh").string());
  const std::string whole = io::format_bvh(m);
  for (const int piece : {1, 7, 100}) {
    io::BvhFrameWriter w(frames(m, 0, std::min(piece, m.frames())));
    std::string text = w.header(m.frames());
    for (int f = 0; f < m.frames(); f += piece)
      text += w.lines(frames(m, f, std::min(piece, m.frames() - f)));
    EXPECT_TRUE(text == whole) << "pieces of " << piece;
  }
  io::BvhFrameWriter w(frames(m, 0, 1));
  EXPECT_NE(w.header(0).find("MOTION\nFrames: 0\nFrame Time: 0.0333333333\n"), std::string::npos);
  motion::Motion other = m;
  other.skeleton.joints.pop_back();
  EXPECT_THROW(w.lines(frames(other, 0, 1)), std::invalid_argument);
}
