#include "mamm/report/heatmap.hpp"

#include <stb_image_write.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "mamm/io/atomic_file.hpp"

namespace mamm::report {
namespace {

// A few control points of a viridis-like map (dark blue -> green -> yellow).
constexpr std::array<std::array<double, 3>, 5> kMap = {
    {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};

void colour(double v, unsigned char* rgb) {
  v = std::clamp(v, 0.0, 1.0) * (kMap.size() - 1);
  const size_t i = std::min(static_cast<size_t>(v), kMap.size() - 2);
  const double w = v - static_cast<double>(i);
  for (int c = 0; c < 3; ++c)
    rgb[c] = static_cast<unsigned char>(std::lround((1 - w) * kMap[i][c] + w * kMap[i + 1][c]));
}

void append_bytes(void* ctx, void* data, int size) {
  static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), static_cast<size_t>(size));
}

}  // namespace

std::string heatmap_png(const Eigen::MatrixXd& M, int scale) {
  const int rows = static_cast<int>(M.rows()), cols = static_cast<int>(M.cols());
  if (rows == 0 || cols == 0) return {};
  if (scale <= 0) scale = std::max(1, 1024 / std::max(rows, cols));
  const double lo = M.minCoeff(), hi = M.maxCoeff();
  const int w = cols * scale, h = rows * scale;
  std::vector<unsigned char> img(static_cast<size_t>(w) * h * 3);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      unsigned char rgb[3];
      colour(hi > lo ? (M(r, c) - lo) / (hi - lo) : 0.5, rgb);
      for (int y = 0; y < scale; ++y) {
        for (int x = 0; x < scale; ++x) {
          unsigned char* px = &img[(static_cast<size_t>(r * scale + y) * w + c * scale + x) * 3];
          px[0] = rgb[0];
          px[1] = rgb[1];
          px[2] = rgb[2];
        }
      }
    }
  }
  std::string out;
  stbi_write_png_to_func(append_bytes, &out, w, h, 3, img.data(), w * 3);
  return out;
}

void write_heatmap(const std::string& path, const Eigen::MatrixXd& M) {
  io::write_file_atomically(path, heatmap_png(M));
}

}  // namespace mamm::report
