#include "mamm/report/lineplot.hpp"

#include <stb_image_write.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "mamm/io/atomic_file.hpp"

namespace mamm::report {
namespace {

constexpr unsigned char kColours[8][3] = {{31, 119, 180},  {255, 127, 14},  {44, 160, 44},
                                          {214, 39, 40},   {148, 103, 189}, {140, 86, 75},
                                          {227, 119, 194}, {127, 127, 127}};

struct Canvas {
  int w, h;
  std::vector<unsigned char> px;
  Canvas(int width, int height)
      : w(width), h(height), px(static_cast<size_t>(width) * height * 3, 255) {}
  void set(int x, int y, const unsigned char* c) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    unsigned char* p = &px[(static_cast<size_t>(y) * w + x) * 3];
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
  }
  void line(int x0, int y0, int x1, int y1, const unsigned char* c) {  // Bresenham
    const int dx = std::abs(x1 - x0), sx = x0 < x1 ? 1 : -1;
    const int dy = -std::abs(y1 - y0), sy = y0 < y1 ? 1 : -1;
    int err = dx + dy;
    while (true) {
      set(x0, y0, c);
      if (x0 == x1 && y0 == y1) break;
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x0 += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y0 += sy;
      }
    }
  }
};

void append_bytes(void* ctx, void* data, int size) {
  static_cast<std::string*>(ctx)->append(static_cast<const char*>(data), static_cast<size_t>(size));
}

}  // namespace

std::string line_plot_png(const Eigen::MatrixXd& Y, int width, int height) {
  Canvas c(width, height);
  const int m = 10;  // margin
  const unsigned char grey[3] = {200, 200, 200};
  c.line(m, m, width - m, m, grey);
  c.line(m, height - m, width - m, height - m, grey);
  c.line(m, m, m, height - m, grey);
  c.line(width - m, m, width - m, height - m, grey);
  if (Y.size() > 0) {
    double lo = Y.minCoeff(), hi = Y.maxCoeff();
    if (hi <= lo) {
      lo -= 1;
      hi += 1;
    }
    auto px = [&](Eigen::Index f) {
      return m + static_cast<int>(
                     std::lround((width - 2.0 * m) * static_cast<double>(f) /
                                 std::max<double>(1.0, static_cast<double>(Y.rows() - 1))));
    };
    auto py = [&](double v) {
      return height - m - static_cast<int>(std::lround((height - 2.0 * m) * (v - lo) / (hi - lo)));
    };
    if (lo < 0 && hi > 0) c.line(m, py(0.0), width - m, py(0.0), grey);
    for (Eigen::Index d = 0; d < Y.cols(); ++d) {
      for (Eigen::Index f = 1; f < Y.rows(); ++f)
        c.line(px(f - 1), py(Y(f - 1, d)), px(f), py(Y(f, d)), kColours[d % 8]);
    }
  }
  std::string out;
  stbi_write_png_to_func(append_bytes, &out, width, height, 3, c.px.data(), width * 3);
  return out;
}

void write_line_plot(const std::string& path, const Eigen::MatrixXd& Y) {
  io::write_file_atomically(path, line_plot_png(Y));
}

}  // namespace mamm::report
