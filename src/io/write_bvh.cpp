#include "mamm/io/write_bvh.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/motion/rotation.hpp"
#include "parallel/workers.hpp"

namespace mamm::io {
namespace {

using motion::Motion;

void append_number(std::string& out, double v) {
  if (v == 0.0) v = 0.0;  // no "-0"
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip form
  out.append(buf, res.ptr);
}

// The joint's rotation axes in its original order, completed with the missing ones in Z, Y, X
// order.
std::array<int, 3> write_order(const motion::Joint& j) {
  std::vector<int> axes = j.rotation_axes();
  for (int a : {2, 1, 0}) {
    if (std::find(axes.begin(), axes.end(), a) == axes.end()) axes.push_back(a);
  }
  return {axes[0], axes[1], axes[2]};
}

// True when some frame's translation of joint j is farther than `tolerance` (file units) from its
// OFFSET: the joint needs position channels.
bool animated_translation(const Motion& m, int j, double tolerance) {
  const Eigen::RowVector3d off = m.skeleton.joints[j].offset.transpose();
  for (int f = 0; f < m.frames(); ++f) {
    if ((m.translations.block<1, 3>(f, 3 * j) - off).norm() > tolerance) return true;
  }
  return false;
}

// "Frame Time: T\n" for a rate, T in fixed notation: 10 decimals ("0.0333333333", the usual form of
// the common rates), one more per decade below 1 ms down to 13 at kMinFrameTime, so T keeps at
// least 8 significant digits. Throws std::invalid_argument unless the printed T is in the range
// parse_bvh reads (a NaN, zero, negative or huge rate), so the writer never writes a file the
// reader refuses.
void append_frame_time(std::string& out, double fps) {
  const double dt = 1.0 / fps;
  int decimals = 10;
  for (double decade = 1e-3; dt < decade && decimals < 13; decade /= 10.0) ++decimals;
  char buf[64];
  // to_chars, not printf: no locale's decimal comma.
  const auto res = std::to_chars(buf, buf + sizeof(buf), dt, std::chars_format::fixed, decimals);
  double back = 0.0;
  const bool fits = res.ec == std::errc() &&
                    std::from_chars(buf, res.ptr, back).ec == std::errc() &&
                    back >= kMinFrameTime && back <= kMaxFrameTime;
  if (!fits) {
    char rate[32];
    std::snprintf(rate, sizeof(rate), "%g", fps);
    throw std::invalid_argument(
        std::string("format_bvh: a rate of ") + rate +
        " fps is outside the Frame Time range that parse_bvh reads (0.000001 to 3600 s)");
  }
  out += "Frame Time: ";
  out.append(buf, res.ptr);
  out += '\n';
}

const char* const kRotName[3] = {"Xrotation", "Yrotation", "Zrotation"};

// The frame lines of m: position channels where `positions` says, Euler angles in `order`, each
// the solution nearest the previous frame's (`prev`, updated: the last frame's on return).
// Frames per formatting chunk of append_frames: fixed, so the text is the same on any thread count.
constexpr int kFormatFrames = 32;

// The frame lines of m appended to `out`. First the Euler angles, joint by joint in frame order
// (each continuous with the frame before; `prev` holds the angles of the frame before the first
// and is left at the last frame's), then the numbers formatted by chunks of kFormatFrames frames
// side by side on up to `threads` threads, each into its own string, appended in order.
void append_frames(std::string& out, const Motion& m, const std::vector<std::array<int, 3>>& order,
                   const std::vector<bool>& positions, std::vector<Eigen::Vector3d>& prev,
                   int threads = 1) {
  const int nj = m.joints(), nf = m.frames();
  if (nf == 0) return;
  Eigen::MatrixXd angles(nf, 3 * nj);  // frame by (joint, channel in write order), degrees
  const int joint_chunks = (nj + 7) / 8;
  auto euler = [&](int chunk, int /*thread*/) {
    for (int j = chunk * 8; j < std::min(nj, chunk * 8 + 8); ++j) {
      Eigen::Vector3d p = prev[static_cast<size_t>(j)];
      for (int f = 0; f < nf; ++f) {
        p = motion::quaternion_to_euler(m.rotation(f, j), order[static_cast<size_t>(j)], p);
        angles.block<1, 3>(f, 3 * j) = p.transpose();
      }
      prev[static_cast<size_t>(j)] = p;
    }
  };
  const int frame_chunks = (nf + kFormatFrames - 1) / kFormatFrames;
  std::vector<std::string> parts(static_cast<size_t>(frame_chunks));
  auto format = [&](int chunk, int /*thread*/) {
    std::string& text = parts[static_cast<size_t>(chunk)];
    text.reserve(static_cast<size_t>(kFormatFrames) * nj * 3 * 12);
    for (int f = chunk * kFormatFrames; f < std::min(nf, (chunk + 1) * kFormatFrames); ++f) {
      for (int j = 0; j < nj; ++j) {
        if (positions[static_cast<size_t>(j)]) {
          for (int a = 0; a < 3; ++a) {
            append_number(text, m.translations(f, 3 * j + a));
            text += ' ';
          }
        }
        for (int a = 0; a < 3; ++a) {
          append_number(text, angles(f, 3 * j + a));
          text += (j == nj - 1 && a == 2) ? '\n' : ' ';
        }
      }
    }
  };
  if (threads > 1 && frame_chunks > 1) {
    parallel::Lease lease(threads);
    lease.workers().run(joint_chunks, euler);
    lease.workers().run(frame_chunks, format);
  } else {
    for (int c = 0; c < joint_chunks; ++c) euler(c, 0);
    for (int c = 0; c < frame_chunks; ++c) format(c, 0);
  }
  for (const std::string& t : parts) out += t;
}

}  // namespace

std::string format_bvh(const Motion& m, int threads) {
  const int nj = m.joints();
  std::vector<std::array<int, 3>> order(nj);
  std::vector<bool> positions(nj, false);
  // Position channels equal to the OFFSET up to this (file units) are dropped: Blender re-exports
  // write every joint's OFFSET again as position channels, rounded.
  const double tolerance = kDropPositionTolerance * m.skeleton.rest_extent();
  for (int j = 0; j < nj; ++j) {
    order[j] = write_order(m.skeleton.joints[j]);
    positions[j] = j == 0 || animated_translation(m, j, tolerance);
  }
  std::string out;
  out.reserve(static_cast<size_t>(m.frames()) * nj * 3 * 12 + 4096);
  out += "HIERARCHY\n";
  std::vector<int> open;  // joints whose '{' is written and '}' is not
  auto indent = [&](size_t depth) { out.append(depth, '\t'); };
  auto close_top = [&]() {
    const motion::Joint& j = m.skeleton.joints[open.back()];
    if (j.end_site) {
      indent(open.size());
      out += "End Site\n";
      indent(open.size());
      out += "{\n";
      indent(open.size() + 1);
      out += "OFFSET";
      for (int a = 0; a < 3; ++a) {
        out += ' ';
        append_number(out, (*j.end_site)[a]);
      }
      out += '\n';
      indent(open.size());
      out += "}\n";
    }
    open.pop_back();
    indent(open.size());
    out += "}\n";
  };
  for (int j = 0; j < nj; ++j) {
    const motion::Joint& joint = m.skeleton.joints[j];
    while (!open.empty() && open.back() != joint.parent) close_top();
    indent(open.size());
    out += (j == 0 ? "ROOT " : "JOINT ") + joint.name + "\n";
    indent(open.size());
    out += "{\n";
    indent(open.size() + 1);
    // A joint with position channels gets OFFSET 0 0 0 and its whole translation in the channels:
    // Blender replaces the OFFSET by the channels, three.js adds the two, so only then do they
    // agree.
    out += "OFFSET";
    for (int a = 0; a < 3; ++a) {
      out += ' ';
      append_number(out, positions[j] ? 0.0 : joint.offset[a]);
    }
    out += '\n';
    indent(open.size() + 1);
    out += positions[j] ? "CHANNELS 6 Xposition Yposition Zposition" : "CHANNELS 3";
    for (int a : order[j]) {
      out += ' ';
      out += kRotName[a];
    }
    out += '\n';
    open.push_back(j);
  }
  while (!open.empty()) close_top();

  out += "MOTION\nFrames: " + std::to_string(m.frames()) + "\n";
  append_frame_time(out, m.fps);
  std::vector<Eigen::Vector3d> prev(nj, Eigen::Vector3d::Zero());
  append_frames(out, m, order, positions, prev, threads);
  return out;
}

BvhFrameWriter::BvhFrameWriter(const Motion& first) {
  const int nj = first.joints();
  const double tolerance = kDropPositionTolerance * first.skeleton.rest_extent();
  for (int j = 0; j < nj; ++j) {
    order_.push_back(write_order(first.skeleton.joints[j]));
    positions_.push_back(j == 0 || animated_translation(first, j, tolerance));
  }
  prev_.assign(static_cast<size_t>(nj), Eigen::Vector3d::Zero());
  const std::string text = format_bvh(first);
  hierarchy_ = text.substr(0, text.find("MOTION\n"));
  const size_t time_at = text.find("Frame Time:", hierarchy_.size());
  frame_time_ = text.substr(time_at, text.find('\n', time_at) + 1 - time_at);
}

std::string BvhFrameWriter::header(int frames) const {
  return hierarchy_ + "MOTION\nFrames: " + std::to_string(frames) + "\n" + frame_time_;
}

std::string BvhFrameWriter::lines(const Motion& piece) {
  if (piece.joints() != static_cast<int>(order_.size())) {
    throw std::invalid_argument("BvhFrameWriter: the piece has " + std::to_string(piece.joints()) +
                                " joints, the header " + std::to_string(order_.size()));
  }
  std::string out;
  append_frames(out, piece, order_, positions_, prev_);
  return out;
}

void write_bvh(const std::string& path, const Motion& motion, int threads) {
  write_file_atomically(path, format_bvh(motion, threads));
}

}  // namespace mamm::io
