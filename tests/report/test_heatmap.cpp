// Heat maps as a reader sees them: the decoded PNG's matrix cells, title, ticks and colour bar.
#include <gtest/gtest.h>
#include <stb_image.h>

#include <array>
#include <string>
#include <vector>

#include "mamm/report/heatmap.hpp"

using namespace mamm;

namespace {

struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> px;
  std::array<int, 3> at(int x, int y) const {
    const unsigned char* p = &px[(static_cast<size_t>(y) * w + x) * 3];
    return {p[0], p[1], p[2]};
  }
};

Image decode(const std::string& png) {
  Image im;
  int n = 0;
  unsigned char* data = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(png.data()),
                                              static_cast<int>(png.size()), &im.w, &im.h, &n, 3);
  EXPECT_NE(data, nullptr);
  if (data) {
    im.px.assign(data, data + static_cast<size_t>(im.w) * im.h * 3);
    stbi_image_free(data);
  }
  return im;
}

constexpr std::array<int, 3> kLow = {68, 1, 84}, kHigh = {253, 231, 37}, kInk = {0, 0, 0};

}  // namespace

TEST(Heatmap, PlainMapIsTheMatrixAlone) {
  Eigen::MatrixXd M(2, 3);
  M << 0, 1, 2, 3, 4, 5;
  const Image im = decode(report::heatmap_png(M, 4));
  ASSERT_EQ(im.w, 12);
  ASSERT_EQ(im.h, 8);
  EXPECT_EQ(im.at(0, 0), kLow);
  EXPECT_EQ(im.at(11, 7), kHigh);
}

// A 20 x 30 matrix rising to the bottom right: its cells, then ink for the title above, the
// ticks and numbers on the left and below, and a colour bar on the right from the maximum at the
// top to the minimum at the bottom.
TEST(Heatmap, LabelledMapHasTitleTicksAndColourBar) {
  Eigen::MatrixXd M(20, 30);
  for (int r = 0; r < 20; ++r)
    for (int c = 0; c < 30; ++c) M(r, c) = r * 30 + c;
  const std::string png =
      report::heatmap_png(M, {"D_Y: test", "output patch", "original patch"}, 9);
  const Image im = decode(png);
  ASSERT_GT(im.w, 270);
  ASSERT_GT(im.h, 180);
  // The matrix: the first pixel of the low colour is its top left cell.
  int x0 = -1, y0 = -1;
  for (int y = 0; y < im.h && x0 < 0; ++y)
    for (int x = 0; x < im.w && x0 < 0; ++x)
      if (im.at(x, y) == kLow) x0 = x, y0 = y;
  ASSERT_GE(x0, 0);
  EXPECT_EQ(im.at(x0 + 8, y0 + 8), kLow);
  EXPECT_EQ(im.at(x0 + 29 * 9 + 4, y0 + 19 * 9 + 4), kHigh);
  auto ink_in = [&](int xa, int ya, int xb, int yb) {
    int n = 0;
    for (int y = std::max(0, ya); y < std::min(im.h, yb); ++y)
      for (int x = std::max(0, xa); x < std::min(im.w, xb); ++x) n += im.at(x, y) == kInk;
    return n;
  };
  EXPECT_GT(ink_in(0, 0, im.w, y0 - 2), 20) << "no title above the matrix";
  EXPECT_GT(ink_in(0, y0, x0 - 2, y0 + 180), 20) << "no row ticks or numbers on the left";
  EXPECT_GT(ink_in(x0, y0 + 182, x0 + 270, im.h), 20) << "no column ticks or numbers below";
  // The colour bar: some column right of the matrix runs from kHigh (top) to kLow (bottom).
  bool bar = false;
  for (int x = x0 + 271; x < im.w && !bar; ++x)
    bar = im.at(x, y0) == kHigh && im.at(x, y0 + 179) == kLow;
  EXPECT_TRUE(bar) << "no colour bar from the maximum to the minimum";
  EXPECT_GT(ink_in(x0 + 271, y0, im.w, y0 + 180), 40) << "no range numbers beside the bar";
  // Scale 0 makes the longer side at least 256 pixels.
  const Image small = decode(report::heatmap_png(Eigen::MatrixXd::Identity(4, 4), {"I", "r", "c"}));
  EXPECT_GT(small.w, 256);
}
