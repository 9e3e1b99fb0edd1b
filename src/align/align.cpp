#include "mamm/align/align.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "mamm/ot/solve_fsugw.hpp"
#include "mamm/patch/patches.hpp"

namespace mamm::align {
namespace {

using Clock = std::chrono::steady_clock;
using patch::PatchSpec;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Normaliser of a distance matrix: its max, or the mean of its off-diagonal entries.
double normaliser(const Eigen::MatrixXd& D, Normalization how) {
  double n = 0.0;
  if (how == Normalization::Max) {
    n = D.maxCoeff();
  } else if (D.rows() > 1) {
    n = D.sum() / static_cast<double>(D.rows() * (D.rows() - 1));  // zero diagonal
  }
  return n > 0.0 ? n : 1.0;
}

// Maps a frame of a sequence of `from` frames to the nearest frame of its resampling to `to`
// frames (align_corners = false, as resample_frames).
int map_frame(int f, int from, int to) {
  const double pos = (f + 0.5) * to / static_cast<double>(from) - 0.5;
  return std::clamp(static_cast<int>(std::lround(pos)), 0, to - 1);
}

// Everything one stage's solves share: the stage's sequences, distances and constraint hooks.
struct StageProblem {
  Eigen::MatrixXd Xk, Yk;          // stage-length original and control frames
  PatchSpec spec_x, spec_y;
  int lx = 0, ly = 0, ne = 0;      // original patches, control patches, soft-keyframe examples
  double n_x = 1.0;                // D_X's normaliser (also scales the W cost)
  Eigen::MatrixXd D_X, D_Y;        // (lx+ne)^2 and (ly+ne)^2, normalised
  Eigen::MatrixXd C_examples;      // ne x ne W cost among the examples
  Eigen::VectorXd a, b;
  ot::PlanMask mask;               // empty when there is nothing to mask
  std::vector<ot::FixedRow> fixed;
  std::vector<std::pair<int, int>> hard_patches;  // (output patch, original patch)
};

StageProblem make_stage(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, int len_x, int len_y,
                        const AlignOptions& opt, const Constraints& cons) {
  StageProblem s;
  s.Xk = resample_frames(X, len_x, false);
  s.Yk = resample_frames(Y, len_y, opt.loop);
  s.spec_x = PatchSpec{opt.patch, false};
  s.spec_y = PatchSpec{opt.patch, opt.loop};
  s.lx = s.spec_x.count(len_x);
  s.ly = s.spec_y.count(len_y);
  s.ne = static_cast<int>(cons.soft.size());
  const int fx = static_cast<int>(X.rows());
  const int fy = static_cast<int>(Y.rows());

  const Eigen::MatrixXd dx = patch::self_distances(s.Xk, s.spec_x);
  const Eigen::MatrixXd dy = patch::self_distances(s.Yk, s.spec_y);
  s.n_x = normaliser(dx, opt.normalize);
  const double n_y = normaliser(dy, opt.normalize);

  // Soft keyframes (ALGORITHM.md §5): example patches appended to both sides.
  std::vector<int> ex_col(s.ne);
  Eigen::MatrixXd ey(s.ne, dy.rows());  // distances from each control example to each control patch
  Eigen::MatrixXd eyy(s.ne, s.ne);
  if (s.ne > 0) {
    const Eigen::MatrixXd py = patch::extract(s.Yk, s.spec_y);
    Eigen::MatrixXd ye(s.ne, py.cols());
    for (int e = 0; e < s.ne; ++e) {
      const SoftKeyframe& k = cons.soft[e];
      ex_col[e] = s.spec_x.patch_at(map_frame(k.frame, fx, len_x), len_x);
      if (k.control_frame >= 0) {
        ye.row(e) = py.row(s.spec_y.patch_at(map_frame(k.control_frame, fy, len_y), len_y));
      } else {
        ye.row(e) = k.control_value.transpose().replicate(1, opt.patch);
      }
    }
    for (int e = 0; e < s.ne; ++e) {
      ey.row(e) = (py.rowwise() - ye.row(e)).rowwise().norm().transpose();
      for (int f = 0; f < s.ne; ++f) eyy(e, f) = (ye.row(e) - ye.row(f)).norm();
    }
  }
  s.D_X.resize(s.lx + s.ne, s.lx + s.ne);
  s.D_X.topLeftCorner(s.lx, s.lx) = dx / s.n_x;
  s.D_Y.resize(s.ly + s.ne, s.ly + s.ne);
  s.D_Y.topLeftCorner(s.ly, s.ly) = dy / n_y;
  s.C_examples.resize(s.ne, s.ne);
  for (int e = 0; e < s.ne; ++e) {
    s.D_X.block(0, s.lx + e, s.lx, 1) = dx.col(ex_col[e]) / s.n_x;
    s.D_X.block(s.lx + e, 0, 1, s.lx) = dx.row(ex_col[e]) / s.n_x;
    s.D_Y.block(0, s.ly + e, s.ly, 1) = ey.row(e).transpose() / n_y;
    s.D_Y.block(s.ly + e, 0, 1, s.ly) = ey.row(e) / n_y;
    for (int f = 0; f < s.ne; ++f) {
      s.D_X(s.lx + e, s.lx + f) = dx(ex_col[e], ex_col[f]) / s.n_x;
      s.D_Y(s.ly + e, s.ly + f) = eyy(e, f) / n_y;
      s.C_examples(e, f) = dx(ex_col[e], ex_col[f]) / s.n_x;
    }
  }
  s.a.resize(s.ly + s.ne);
  s.b.resize(s.lx + s.ne);
  s.a.head(s.ly).setConstant(1.0 / s.ly);
  s.b.head(s.lx).setConstant(1.0 / s.lx);
  for (int e = 0; e < s.ne; ++e) {
    s.a[s.ly + e] = cons.soft[e].weight / s.ne;
    s.b[s.lx + e] = cons.soft[e].weight / s.ne;
  }

  // Mask: examples couple only to their own example column; negative keyframes remove columns.
  if (s.ne > 0 || !cons.negative.empty()) {
    s.mask = ot::PlanMask::Ones(s.ly + s.ne, s.lx + s.ne);
    if (s.ne > 0) {
      s.mask.topRightCorner(s.ly, s.ne).setZero();
      s.mask.bottomLeftCorner(s.ne, s.lx).setZero();
      s.mask.bottomRightCorner(s.ne, s.ne).setZero();
      for (int e = 0; e < s.ne; ++e) s.mask(s.ly + e, s.lx + e) = 1;
    }
    for (const NegativeKeyframe& n : cons.negative) {
      const int f0 = map_frame(n.first, fx, len_x);
      const int f1 = map_frame(n.last, fx, len_x);
      // Patch k covers frames k .. k+p-1: it overlaps [f0, f1] when k <= f1 and k+p-1 >= f0.
      const int k0 = std::max(0, f0 - opt.patch + 1);
      const int k1 = std::min(s.lx - 1, f1);
      for (int k = k0; k <= k1; ++k) s.mask.col(k).head(s.ly).setZero();
    }
  }
  for (const HardKeyframe& h : cons.hard) {
    const int row = s.spec_y.patch_at(map_frame(h.control_frame, fy, len_y), len_y);
    const int col = s.spec_x.patch_at(map_frame(h.frame, fx, len_x), len_x);
    if (std::none_of(s.hard_patches.begin(), s.hard_patches.end(), [&](const auto& p) { return p.first == row; })) {
      s.hard_patches.emplace_back(row, col);
      s.fixed.push_back({row, col});
    }
  }
  return s;
}

// Blends the ordinary block of a plan into output frames and pins the hard keyframes' frames.
Eigen::MatrixXd blend_stage(const StageProblem& s, const Eigen::MatrixXd& plan, int len_y) {
  Eigen::MatrixXd out = patch::blend(plan.topLeftCorner(s.ly, s.lx), s.Xk, s.spec_x, len_y, s.spec_y);
  for (const auto& [row, col] : s.hard_patches) {
    for (int t = 0; t < s.spec_x.size; ++t) out.row(s.spec_y.frame(row, t, len_y)) = s.Xk.row(col + t);
  }
  return out;
}

}  // namespace

std::vector<int> pyramid(int length, int stages, int min_length) {
  std::vector<int> lengths;
  double cur = std::nearbyint(0.25 * length);  // round half to even, as numpy and GenMM
  while (cur < length) {
    const int c = static_cast<int>(cur);
    lengths.push_back(lengths.empty() || c > lengths.back() ? c : lengths.back() + 1);
    cur = std::nearbyint(lengths.back() / 0.75);
  }
  lengths.push_back(length);
  if (static_cast<int>(lengths.size()) > stages) lengths.erase(lengths.begin(), lengths.end() - stages);
  for (int& l : lengths) l = std::min(std::max(l, min_length), std::max(length, min_length));
  return lengths;
}

Eigen::MatrixXd resample_frames(const Eigen::MatrixXd& X, int length, bool circular) {
  const int n = static_cast<int>(X.rows());
  if (length == n) return X;
  Eigen::MatrixXd out(length, X.cols());
  for (int j = 0; j < length; ++j) {
    double pos = (j + 0.5) * n / static_cast<double>(length) - 0.5;
    if (circular) {
      pos = std::fmod(pos + n, static_cast<double>(n));
      const int f0 = static_cast<int>(std::floor(pos));
      const double w = pos - f0;
      out.row(j) = (1.0 - w) * X.row(f0 % n) + w * X.row((f0 + 1) % n);
    } else {
      pos = std::clamp(pos, 0.0, static_cast<double>(n - 1));
      const int f0 = std::min(static_cast<int>(std::floor(pos)), n - 1);
      const int f1 = std::min(f0 + 1, n - 1);
      const double w = pos - f0;
      out.row(j) = (1.0 - w) * X.row(f0) + w * X.row(f1);
    }
  }
  return out;
}

AlignResult align(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const AlignOptions& opt,
                  const Constraints& cons, const ProgressCallback& progress) {
  const auto t_start = Clock::now();
  AlignResult res;
  auto invalid = [&](const std::string& m) {
    res.status = AlignStatus::InvalidInput;
    res.message = m;
    return res;
  };
  if (const std::string m = opt.validate(); !m.empty()) return invalid(m);
  if (X.rows() < opt.patch) {
    return invalid("the original has " + std::to_string(X.rows()) + " frames, fewer than one patch of " +
                   std::to_string(opt.patch));
  }
  if (Y.rows() < opt.patch) {
    return invalid("the control has " + std::to_string(Y.rows()) + " frames, fewer than one patch of " +
                   std::to_string(opt.patch));
  }
  if (X.cols() < 1 || Y.cols() < 1) return invalid("the original and the control need at least one channel");
  if (!X.allFinite()) return invalid("the original's features contain NaN or infinity");
  if (!Y.allFinite()) return invalid("the control contains NaN or infinity");
  if (const std::string m = cons.validate(static_cast<int>(X.rows()), static_cast<int>(Y.rows()), static_cast<int>(Y.cols()));
      !m.empty()) {
    return invalid(m);
  }

  const std::vector<int> lx = pyramid(static_cast<int>(X.rows()), opt.stages, opt.patch);
  const std::vector<int> ly_all = pyramid(static_cast<int>(Y.rows()), opt.stages, opt.patch);
  const int stages = static_cast<int>(std::min(lx.size(), ly_all.size()));
  const std::vector<int> lxs(lx.end() - stages, lx.end());
  const std::vector<int> lys(ly_all.end() - stages, ly_all.end());
  const int total_solves = stages * opt.rounds + 1;
  int solves_done = 0;

  ot::FsugwOptions so;
  so.alpha = opt.alpha;
  so.lambda = opt.lambda;
  so.epsilon = opt.epsilon;
  so.iterations = opt.solver_iterations;

  Eigen::MatrixXd Xp;  // current output frames
  for (int k = 0; k < stages; ++k) {
    const auto t_stage = Clock::now();
    StageReport rep;
    const StageProblem s = make_stage(X, Y, lxs[k], lys[k], opt, cons);
    rep.frames_x = lxs[k];
    rep.frames_y = lys[k];
    rep.patches_x = s.lx;
    rep.patches_y = s.ly;
    const ot::PlanMask* mask = s.mask.size() > 0 ? &s.mask : nullptr;

    auto solve = [&](const ot::FsugwOptions& o, const Eigen::MatrixXd& C, int round) -> bool {
      ot::FsugwResult<double> r = ot::solve_fsugw<double>(s.D_Y, s.D_X, C, s.a, s.b, o, nullptr, mask, s.fixed);
      res.gw_evaluations += r.iterations;
      ++rep.solves;
      if (r.status == ot::FsugwStatus::InvalidInput || r.status == ot::FsugwStatus::NumericalIssue || r.plan.size() == 0) {
        res.status = r.status == ot::FsugwStatus::InvalidInput ? AlignStatus::InvalidInput : AlignStatus::NumericalIssue;
        res.message = "stage " + std::to_string(k + 1) + ": " + r.message;
        return false;
      }
      rep.terms = r.final;
      Xp = blend_stage(s, r.plan, lys[k]);
      res.plan = r.plan.topLeftCorner(s.ly, s.lx);
      ++solves_done;
      if (progress && !progress({k, stages, round, opt.rounds, static_cast<double>(solves_done) / total_solves})) {
        res.status = AlignStatus::Cancelled;
        res.message = "cancelled";
        return false;
      }
      return true;
    };

    if (k == 0) {
      // The GW-only start: structure first, no fidelity term (paper: "minimizing only L_GW").
      ot::FsugwOptions gw_only = so;
      gw_only.alpha = 1.0;
      if (!solve(gw_only, Eigen::MatrixXd(), -1)) return res;
    } else {
      Xp = resample_frames(Xp, lys[k], opt.loop);
    }
    for (int r = 0; r < opt.rounds; ++r) {
      Eigen::MatrixXd C = Eigen::MatrixXd::Zero(s.ly + s.ne, s.lx + s.ne);
      C.topLeftCorner(s.ly, s.lx) = patch::distances(Xp, s.spec_y, s.Xk, s.spec_x) / s.n_x;
      C.bottomRightCorner(s.ne, s.ne) = s.C_examples;
      if (!solve(so, C, r)) return res;
    }
    rep.seconds = seconds_since(t_stage);
    res.stages.push_back(rep);
  }
  res.output = Xp;
  res.seconds = seconds_since(t_start);
  res.status = AlignStatus::Success;
  res.message = "aligned " + std::to_string(X.rows()) + " original frames to " + std::to_string(Y.rows()) +
                " control frames in " + std::to_string(stages) + " stages";
  return res;
}

}  // namespace mamm::align
