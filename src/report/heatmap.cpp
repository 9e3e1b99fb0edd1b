#include "mamm/report/heatmap.hpp"

#include <stb_easy_font.h>
#include <stb_image_write.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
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

// An RGB image on which text, lines and rectangles are drawn; (x, y) from the top left.
struct Canvas {
  int w, h;
  std::vector<unsigned char> px;
  Canvas(int width, int height)
      : w(width), h(height), px(static_cast<size_t>(width) * height * 3, 255) {}
  void set(int x, int y, const unsigned char* rgb) {
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    unsigned char* p = &px[(static_cast<size_t>(y) * w + x) * 3];
    p[0] = rgb[0];
    p[1] = rgb[1];
    p[2] = rgb[2];
  }
  void fill(int x0, int y0, int x1, int y1, const unsigned char* rgb) {  // [x0, x1) x [y0, y1)
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) set(x, y, rgb);
  }
};

constexpr unsigned char kInk[3] = {0, 0, 0};
constexpr int kFont = 2;  // pixels per stb_easy_font unit: glyphs about 10 by 14 pixels

// Text in stb_easy_font's bitmap font, `kFont` pixels per unit, its top left at (x, y); rotated
// 90 degrees counter-clockwise (reading upwards, its top left at the bottom left) with `vertical`.
// Returns the width in pixels.
int text_width(const std::string& text) {
  std::string t = text;
  return kFont * stb_easy_font_width(t.data());
}
void draw_text(Canvas& c, int x, int y, const std::string& text, bool vertical = false) {
  std::string t;
  for (char ch : text) t += (ch >= 32 && ch < 127) ? ch : '?';
  std::vector<char> buf(t.size() * 2000 + 64);  // a glyph takes up to about 1 KB of quads
  const int quads =
      stb_easy_font_print(0, 0, t.data(), nullptr, buf.data(), static_cast<int>(buf.size()));
  for (int q = 0; q < quads; ++q) {
    float v[4][4];  // x, y, z, colour per vertex
    for (int k = 0; k < 4; ++k)
      std::copy_n(buf.data() + (static_cast<size_t>(q) * 4 + k) * 16, 16,
                  reinterpret_cast<char*>(v[k]));
    const int qx0 = kFont * static_cast<int>(std::lround(std::min(v[0][0], v[2][0])));
    const int qx1 = kFont * static_cast<int>(std::lround(std::max(v[0][0], v[2][0])));
    const int qy0 = kFont * static_cast<int>(std::lround(std::min(v[0][1], v[2][1])));
    const int qy1 = kFont * static_cast<int>(std::lround(std::max(v[0][1], v[2][1])));
    for (int yy = qy0; yy < qy1; ++yy) {
      for (int xx = qx0; xx < qx1; ++xx) {
        if (vertical) {
          c.set(x + yy, y - xx, kInk);
        } else {
          c.set(x + xx, y + yy, kInk);
        }
      }
    }
  }
}

// A round step (1, 2 or 5 times a power of ten) giving at most `most` ticks over n indices.
int tick_step(int n, int most) {
  for (int p = 1;; p *= 10) {
    for (int m : {1, 2, 5}) {
      if (n <= 1 || (n - 1) / (m * p) + 1 <= most) return m * p;
    }
  }
}

std::string format_value(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.4g", v);
  return buf;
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

std::string heatmap_png(const Eigen::MatrixXd& M, const HeatmapLabels& labels, int scale) {
  const int rows = static_cast<int>(M.rows()), cols = static_cast<int>(M.cols());
  if (rows == 0 || cols == 0) return {};
  if (scale <= 0) {
    const int n = std::max(rows, cols);
    scale = std::clamp((256 + n - 1) / n, 1, std::max(1, 1024 / n));
  }
  const double lo = M.minCoeff(), hi = M.maxCoeff();
  const int mw = cols * scale, mh = rows * scale;
  // Margins: the title above; row ticks, their numbers and the row axis name on the left; column
  // ticks, numbers and name below; the colour bar and its two values on the right.
  const int glyph_h = 7 * kFont, tick = 6, gap = 6;
  const std::string lo_text = format_value(lo), hi_text = format_value(hi);
  const int top = gap + glyph_h + 2 * gap;
  const int left = gap + glyph_h + gap + text_width(std::to_string(rows - 1)) + gap + tick;
  const int bottom = tick + gap + glyph_h + gap + glyph_h + 3 * gap;  // room for descenders
  const int bar_w = 16;
  const int right =
      3 * gap + bar_w + gap + std::max(text_width(lo_text), text_width(hi_text)) + gap;
  const int title_w = text_width(labels.title);
  const int w = std::max(left + mw + right, title_w + 2 * gap), h = top + mh + bottom;
  Canvas c(w, h);

  for (int r = 0; r < rows; ++r) {
    for (int col = 0; col < cols; ++col) {
      unsigned char rgb[3];
      colour(hi > lo ? (M(r, col) - lo) / (hi - lo) : 0.5, rgb);
      c.fill(left + col * scale, top + r * scale, left + (col + 1) * scale, top + (r + 1) * scale,
             rgb);
    }
  }
  // Frame, ticks at the cells' centres, indices.
  c.fill(left - 1, top - 1, left + mw + 1, top, kInk);
  c.fill(left - 1, top + mh, left + mw + 1, top + mh + 1, kInk);
  c.fill(left - 1, top - 1, left, top + mh + 1, kInk);
  c.fill(left + mw, top - 1, left + mw + 1, top + mh + 1, kInk);
  const int row_step = tick_step(rows, std::max(2, mh / (3 * glyph_h)));
  for (int r = 0; r < rows; r += row_step) {
    const int y = top + r * scale + scale / 2;
    c.fill(left - 1 - tick, y, left - 1, y + 1, kInk);
    const std::string t = std::to_string(r);
    draw_text(c, left - 1 - tick - gap - text_width(t), y - glyph_h / 2, t);
  }
  const int col_step = tick_step(cols, std::max(2, mw / (text_width(std::to_string(cols)) + 24)));
  for (int col = 0; col < cols; col += col_step) {
    const int x = left + col * scale + scale / 2;
    c.fill(x, top + mh + 1, x + 1, top + mh + 1 + tick, kInk);
    const std::string t = std::to_string(col);
    draw_text(c, x - text_width(t) / 2, top + mh + 1 + tick + gap, t);
  }
  // Axis names and the title.
  draw_text(c, left + (mw - text_width(labels.cols)) / 2, top + mh + tick + 2 * gap + glyph_h + gap,
            labels.cols);
  draw_text(c, gap, top + (mh + text_width(labels.rows)) / 2, labels.rows, true);
  draw_text(c, std::max(gap, left + (mw - title_w) / 2), gap, labels.title);
  // Colour bar: the maximum at the top, the minimum at the bottom.
  const int bx = left + mw + 3 * gap;
  for (int y = 0; y < mh; ++y) {
    unsigned char rgb[3];
    colour(mh > 1 ? 1.0 - static_cast<double>(y) / (mh - 1) : 0.5, rgb);
    c.fill(bx, top + y, bx + bar_w, top + y + 1, rgb);
  }
  c.fill(bx - 1, top - 1, bx + bar_w + 1, top, kInk);
  c.fill(bx - 1, top + mh, bx + bar_w + 1, top + mh + 1, kInk);
  c.fill(bx - 1, top - 1, bx, top + mh + 1, kInk);
  c.fill(bx + bar_w, top - 1, bx + bar_w + 1, top + mh + 1, kInk);
  draw_text(c, bx + bar_w + gap, top, hi_text);
  draw_text(c, bx + bar_w + gap, top + mh - glyph_h, lo_text);

  std::string out;
  stbi_write_png_to_func(append_bytes, &out, w, h, 3, c.px.data(), w * 3);
  return out;
}

void write_heatmap(const std::string& path, const Eigen::MatrixXd& M) {
  io::write_file_atomically(path, heatmap_png(M));
}

void write_heatmap(const std::string& path, const Eigen::MatrixXd& M, const HeatmapLabels& labels) {
  io::write_file_atomically(path, heatmap_png(M, labels));
}

}  // namespace mamm::report
