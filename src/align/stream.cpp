#include "mamm/align/stream.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "examples.hpp"
#include "mamm/ot/low_rank.hpp"
#include "mamm/ot/solve_fsugw.hpp"
#include "mamm/patch/patches.hpp"
#include "normaliser.hpp"

namespace mamm::align {
namespace {

using patch::PatchSpec;

// X centred in its first `dims` principal coordinates (exact eigenvectors of the C x C
// covariance, largest first); X centred when it has no more than `dims` columns. Distances
// between frames barely change (ALGORITHM.md §8) and patches get dims instead of C channels.
Eigen::MatrixXd principal_coordinates(const Eigen::MatrixXd& X, int dims) {
  const Eigen::MatrixXd centred = X.rowwise() - X.colwise().mean();
  if (X.cols() <= dims) return centred;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(centred.transpose() * centred);
  return centred * eig.eigenvectors().rightCols(dims).rowwise().reverse();
}

// Rows [first, end) of a matrix holding rows [base, base + rows) of a longer sequence.
Eigen::MatrixXd rows_of(const Eigen::MatrixXd& M, int base, int first, int end) {
  return M.middleRows(first - base, end - first);
}

// Drops rows before `first` of a matrix holding rows from `base` on.
void drop_before(Eigen::MatrixXd& M, int& base, int first) {
  if (first <= base) return;
  const int keep = static_cast<int>(M.rows()) - (first - base);
  M = Eigen::MatrixXd(M.bottomRows(std::max(keep, 0)));
  base = first;
}

void append_rows(Eigen::MatrixXd& M, const Eigen::MatrixXd& rows) {
  if (rows.rows() == 0) return;
  if (M.rows() == 0) {
    M = rows;
    return;
  }
  const Eigen::Index r = M.rows();
  M.conservativeResize(r + rows.rows(), Eigen::NoChange);
  M.bottomRows(rows.rows()) = rows;
}

}  // namespace

int StreamOptions::frames_for(double seconds, double fps) {
  return std::max(1, static_cast<int>(std::lround(seconds * fps)));
}

std::string StreamOptions::validate(int patch) const {
  std::string m;
  auto add = [&](const std::string& s) { m += (m.empty() ? "" : "; ") + s; };
  if (lookahead < 1)
    add("lookahead must be at least 1 frame (got " + std::to_string(lookahead) + ")");
  if (hop < 1 || hop > std::max(lookahead, 1))
    add("hop must be from 1 to the lookahead " + std::to_string(lookahead) + " (got " +
        std::to_string(hop) + ")");
  if (window < 2 * lookahead + 2 * patch)
    add("window must be at least 2 lookahead + 2 patch = " +
        std::to_string(2 * lookahead + 2 * patch) + " frames (got " + std::to_string(window) + ")");
  if (rounds < 1 || rounds > 100)
    add("rounds must be from 1 to 100 (got " + std::to_string(rounds) + ")");
  if (iterations < 1 || iterations > 10000)
    add("iterations must be from 1 to 10000 (got " + std::to_string(iterations) + ")");
  return m;
}

Stream::Stream(const Eigen::MatrixXd& X, const AlignOptions& options, const StreamOptions& stream,
               const Constraints& constraints)
    : opt_(options), so_(stream), cons_(constraints) {
  if (std::string m = opt_.validate(); !m.empty()) {
    fail(AlignStatus::InvalidInput, m);
    return;
  }
  if (std::string m = so_.validate(opt_.patch); !m.empty()) {
    fail(AlignStatus::InvalidInput, m);
    return;
  }
  if (opt_.loop) {
    fail(AlignStatus::InvalidInput, "a stream has no end to wrap around: loop must be off");
    return;
  }
  if (X.rows() < opt_.patch + 1 || X.cols() < 1) {
    fail(AlignStatus::InvalidInput, "the original has " + std::to_string(X.rows()) +
                                        " frames, fewer than two patches of " +
                                        std::to_string(opt_.patch));
    return;
  }
  if (!X.allFinite()) {
    fail(AlignStatus::InvalidInput, "the original's features contain NaN or infinity");
    return;
  }
  const int fx = static_cast<int>(X.rows());
  // The keyframes' rules are align()'s (the control's length and width are not known yet), and
  // a hard keyframe's control patch must start within the stream: half a patch in or later.
  if (std::string m = cons_.validate(fx, -1, -1); !m.empty()) {
    fail(AlignStatus::InvalidInput, m);
    return;
  }
  for (size_t k = 0; k < cons_.hard.size(); ++k) {
    if (cons_.hard[k].control_frame < opt_.patch / 2) {
      fail(AlignStatus::InvalidInput,
           "hard keyframe " + std::to_string(k + 1) + ": control frame " +
               std::to_string(cons_.hard[k].control_frame) + " is less than half a patch (" +
               std::to_string(opt_.patch / 2) + " frames) in");
      return;
    }
  }
  X_ = X;
  // The library schedule streams as the fast one does over the whole original (its selection
  // needs the whole control).
  Z_ = opt_.schedule != Schedule::Exact ? principal_coordinates(X, opt_.pca_dims)
                                        : Eigen::MatrixXd(X.rowwise() - X.colwise().mean());
  const PatchSpec spec{opt_.patch, false};
  lx_ = spec.count(fx);
  const Eigen::MatrixXd dx = patch::self_distances(Z_, spec, opt_.thread_count());
  n_x_ = normaliser(dx, opt_.normalize);
  D_X_ = dx / n_x_;
  if (opt_.single_precision()) {
    D_Xf_ = D_X_.cast<float>();
    ot::low_rank_symmetric<float>(D_Xf_, std::min(opt_.rank_x, lx_), U_Xf_, W_Xf_, 12345,
                                  opt_.thread_count());
  } else {
    ot::low_rank_symmetric<double>(D_X_, std::min(opt_.rank_x, lx_), U_X_, W_X_, 12345,
                                   opt_.thread_count());
  }
  std::vector<bool> masked(static_cast<size_t>(lx_), false);
  for (const NegativeKeyframe& r : cons_.negative) {
    // Patch k covers frames k .. k+p-1: it overlaps [first, last] when k <= last, k+p-1 >= first.
    for (int k = std::max(0, r.first - opt_.patch + 1); k <= std::min(lx_ - 1, r.last); ++k)
      masked[static_cast<size_t>(k)] = true;
  }
  for (int k = 0; k < lx_; ++k)
    if (masked[static_cast<size_t>(k)]) masked_columns_.push_back(k);
  if (static_cast<int>(masked_columns_.size()) >= lx_) {
    fail(AlignStatus::InvalidInput, "the negative keyframes leave no original patch usable");
    return;
  }
  // A hard keyframe's patch (centred on its frame) must be usable: found here, not at the step
  // that reaches it, mid-stream.
  for (size_t k = 0; k < cons_.hard.size(); ++k) {
    const HardKeyframe& h = cons_.hard[k];
    const int col = std::clamp(h.frame - opt_.patch / 2, 0, lx_ - 1);
    if (masked[static_cast<size_t>(col)]) {
      fail(AlignStatus::InvalidInput,
           "hard keyframe " + std::to_string(k + 1) + ": original frame " +
               std::to_string(h.frame) + " is within half a patch (" +
               std::to_string(opt_.patch / 2) + " frames) of a negative keyframe's range");
      return;
    }
  }
  // The soft keyframes' examples: those given by a value first (they act from the first solve),
  // then by the first frame of their control patch (the order they arrive in).
  for (size_t k = 0; k < cons_.soft.size(); ++k) {
    const SoftKeyframe& e = cons_.soft[k];
    Example ex;
    ex.index = static_cast<int>(k);
    ex.column = std::clamp(e.frame - opt_.patch / 2, 0, lx_ - 1);
    ex.start = e.control_frame < 0 ? -1 : std::max(0, e.control_frame - opt_.patch / 2);
    ex.mass = e.weight / static_cast<double>(cons_.soft.size());
    examples_.push_back(std::move(ex));
  }
  std::stable_sort(examples_.begin(), examples_.end(),
                   [](const Example& a, const Example& b) { return a.start < b.start; });
  pending_.resize(0, X.cols());
  z_out_.resize(0, Z_.cols());
}

AlignStatus Stream::fail(AlignStatus s, const std::string& m) {
  status_ = s;
  message_ = m;
  return s;
}

AlignStatus Stream::push(const Eigen::MatrixXd& rows) {
  if (!ok()) return status_;
  if (finished_) return fail(AlignStatus::InvalidInput, "push after finish");
  if (rows.rows() == 0) return status_;
  if (dims_ < 0) {
    if (rows.cols() < 1) return fail(AlignStatus::InvalidInput, "control frames need a dimension");
    dims_ = static_cast<int>(rows.cols());
    y_.resize(0, dims_);
    // Examples given by a control value: a static patch of it (as align() makes them).
    for (Example& ex : examples_) {
      if (ex.start >= 0) continue;
      const Eigen::VectorXd& v = cons_.soft[static_cast<size_t>(ex.index)].control_value;
      if (v.size() != dims_) {
        return fail(AlignStatus::InvalidInput,
                    "soft keyframe " + std::to_string(ex.index + 1) + ": its control value has " +
                        std::to_string(v.size()) + " values, the control " + std::to_string(dims_));
      }
      ex.patch = v.transpose().replicate(1, opt_.patch);
    }
  }
  if (rows.cols() != dims_) {
    return fail(AlignStatus::InvalidInput, "control frame " + std::to_string(n_) + " has " +
                                               std::to_string(rows.cols()) + " values, expected " +
                                               std::to_string(dims_));
  }
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    if (!rows.row(r).allFinite()) {
      return fail(AlignStatus::InvalidInput,
                  "control frame " + std::to_string(n_ + r) + " contains NaN or infinity");
    }
  }
  // Frame by frame up to each step boundary: a step sees exactly the frames before it. The
  // boundaries are the multiples of hop and, before the first solve, patch + 1 (the first count
  // with two patches): the cold solve runs there, emitting nothing, so that the step which
  // releases the first frames is a warm one (the cold align() took 6x a warm step, and the
  // frames it released waited for it on top of the lookahead).
  const int early = opt_.patch + 1;
  Eigen::Index at = 0;
  while (at < rows.rows()) {
    int to_boundary = so_.hop - n_ % so_.hop;
    if (plan_.rows() == 0 && n_ < early) to_boundary = std::min(to_boundary, early - n_);
    const Eigen::Index take = std::min<Eigen::Index>(to_boundary, rows.rows() - at);
    append(rows, at, take);
    at += take;
    if (n_ % so_.hop == 0) {
      if (!step(false)) return status_;
    } else if (n_ == early && plan_.rows() == 0) {
      if (!step(false, true)) return status_;
    }
  }
  return status_;
}

void Stream::append(const Eigen::MatrixXd& rows, Eigen::Index first, Eigen::Index count) {
  append_rows(y_, rows.middleRows(first, count));
  n_ += static_cast<int>(count);
}

AlignStatus Stream::finish() {
  if (!ok() || finished_) return status_;
  if (n_ < opt_.patch + 1) {
    return fail(AlignStatus::InvalidInput, "the stream has " + std::to_string(n_) +
                                               " control frames, fewer than two patches of " +
                                               std::to_string(opt_.patch));
  }
  if (emitted_ < n_ && !step(true)) return status_;
  finished_ = true;
  return status_;
}

Eigen::MatrixXd Stream::pull() {
  Eigen::MatrixXd out = std::move(pending_);
  pending_.resize(0, X_.cols());
  pulled_carried_ = std::move(pending_carried_);
  pending_carried_.resize(0, carried_.cols());
  return out;
}

void Stream::carry(const Eigen::MatrixXd& values) {
  if (!ok()) return;
  if (n_ > 0) {
    fail(AlignStatus::InvalidInput, "carry() after the first push()");
  } else if (values.size() > 0 && values.rows() != X_.rows()) {
    fail(AlignStatus::InvalidInput, "the carried values have " + std::to_string(values.rows()) +
                                        " rows, the original " + std::to_string(X_.rows()) +
                                        " frames");
  } else if (!values.allFinite()) {
    fail(AlignStatus::InvalidInput, "the carried values contain NaN or infinity");
  } else {
    carried_ = values;
    pending_carried_.resize(0, values.cols());
  }
}

Eigen::MatrixXd Stream::pull_carried() {
  Eigen::MatrixXd out = std::move(pulled_carried_);
  pulled_carried_.resize(0, carried_.cols());
  return out;
}

// D_Y of the window's patches [w0, patches_end): rows and columns of the patches that were
// already there are kept, the new patches' distances to every window patch are computed.
void Stream::grow_distances(int w0, int patches_end) {
  const PatchSpec spec{opt_.patch, false};
  const int keep0 = std::max(w0, p0_);
  const int keep1 = p1_ > keep0 ? p1_ : keep0;  // kept patches [keep0, keep1)
  const int m = patches_end - w0;
  Eigen::MatrixXd d(m, m);
  if (keep1 > keep0) {
    d.block(keep0 - w0, keep0 - w0, keep1 - keep0, keep1 - keep0) =
        d_y_.block(keep0 - p0_, keep0 - p0_, keep1 - keep0, keep1 - keep0);
  }
  // Patches before keep0 exist only at the first step (w0 < p0_ never happens later).
  const int new0 = keep1 > keep0 ? keep1 : w0;
  if (new0 < patches_end) {
    // Frames of the new patches and of the whole window; patch i starts at frame i.
    const Eigen::MatrixXd fw = rows_of(y_, y0_, w0, patches_end + opt_.patch - 1);
    const Eigen::MatrixXd fn = rows_of(y_, y0_, new0, patches_end + opt_.patch - 1);
    const Eigen::MatrixXd dn = patch::distances(fn, spec, fw, spec);  // new by window
    for (int i = new0; i < patches_end; ++i) {
      for (int j = w0; j < patches_end; ++j) {
        if (j >= new0 && j < i) continue;  // the new block's lower half mirrors its upper half
        const double v = i == j ? 0.0 : dn(i - new0, j - w0);
        d(i - w0, j - w0) = v;
        d(j - w0, i - w0) = v;
      }
    }
  }
  d_y_ = std::move(d);
  p0_ = w0;
  p1_ = patches_end;
}

void Stream::trim(int w0) {
  drop_before(y_, y0_, w0);
  drop_before(z_out_, z0_, w0);
}

// Examples whose control patch has arrived join the solves, with that patch kept: it stays in
// y_ until the step after it arrives (the window is longer than a hop and a patch).
void Stream::activate_examples() {
  const int p = opt_.patch;
  const PatchSpec spec{p, false};
  while (active_ < static_cast<int>(examples_.size())) {
    Example& ex = examples_[static_cast<size_t>(active_)];
    if (ex.start >= 0) {
      if (ex.start + p > n_) break;
      ex.patch = patch::extract(rows_of(y_, y0_, ex.start, ex.start + p), spec).row(0);
    }
    ++active_;
  }
}

// D_X with the active examples' rows and columns (each example column is its original patch's
// column of D_X), and its low-rank factors, when the active examples changed.
void Stream::factor_examples() {
  if (factored_ == active_) return;
  const int na = active_;
  std::vector<int> columns;
  for (int e = 0; e < na; ++e) columns.push_back(examples_[static_cast<size_t>(e)].column);
  D_Xa_ = with_example_columns(D_X_, columns);
  const int rank = std::min(opt_.rank_x, lx_ + na);
  if (opt_.single_precision()) {
    D_Xaf_ = D_Xa_.cast<float>();
    ot::low_rank_symmetric<float>(D_Xaf_, rank, U_Xaf_, W_Xaf_, 12345, opt_.thread_count());
  } else {
    ot::low_rank_symmetric<double>(D_Xa_, rank, U_Xa_, W_Xa_, 12345, opt_.thread_count());
  }
  factored_ = na;
}

bool Stream::step(bool last, bool solve_only) {
  const int p = opt_.patch;
  const int m = so_.lookahead - so_.hop + 1;  // frames kept unemitted behind the newest frame
  const int target = last ? n_ : n_ - m;      // frames final after this step
  if (target <= emitted_ && !solve_only) return true;
  if (n_ < p + 1) return true;  // not yet two patches (finish() checks the length)
  const int w0 = std::max(0, n_ - so_.window);
  const int nw = n_ - w0;  // window frames
  const int ly = nw - p + 1;
  const PatchSpec spec{p, false};
  grow_distances(w0, n_ - p + 1);
  activate_examples();
  const int na = active_;  // examples in this step's solves: plan rows ly.., columns lx_..
  const int threads = opt_.thread_count();

  Eigen::MatrixXd plan;  // ly by lx, rows summing to a_i = 1 / ly
  const Eigen::MatrixXd yw = rows_of(y_, y0_, w0, n_);
  if (plan_.rows() == 0) {
    // The first step: a cold alignment of the window, every row free (nothing emitted yet).
    Constraints c;
    c.negative = cons_.negative;
    for (const HardKeyframe& h : cons_.hard)
      if (h.control_frame - p / 2 < ly) c.hard.push_back(h);
    // The active examples, each weight scaled so that align()'s mass weight / #given is this
    // stream's weight / #soft keyframes.
    for (int e = 0; e < na; ++e) {
      SoftKeyframe k = cons_.soft[static_cast<size_t>(examples_[static_cast<size_t>(e)].index)];
      if (k.control_frame >= 0) k.control_frame -= w0;
      k.weight = examples_[static_cast<size_t>(e)].mass * na;
      c.soft.push_back(std::move(k));
    }
    AlignResult r = align(X_, yw, opt_, c);
    if (!r.ok()) {
      fail(r.status, "step at control frame " + std::to_string(n_) + ": " + r.message);
      return false;
    }
    plan = r.plan;
  } else {
    const double n_y = normaliser(d_y_, opt_.normalize);
    // D_Y, (ly + na)^2: the window's patches, then the examples' control patches (distances to
    // them computed as align()'s, on the same normaliser).
    Eigen::MatrixXd py, ye;  // ly by p·dims, na by p·dims
    if (na > 0) {
      py = patch::extract(yw, spec);
      ye.resize(na, py.cols());
      for (int e = 0; e < na; ++e) ye.row(e) = examples_[static_cast<size_t>(e)].patch;
      factor_examples();
    }
    const Eigen::MatrixXd D_Y = with_example_patches(d_y_, py, ye, n_y);
    // Start: the previous rows of the patches that were solved before; a new patch takes the
    // row of the nearest earlier window patch (D_Y; the latest on a tie).
    const int known_end = q0_ + static_cast<int>(plan_.rows());  // patches with a plan row
    plan.resize(ly, lx_);
    for (int i = w0; i < w0 + ly; ++i) {
      if (i < known_end) {
        plan.row(i - w0) = plan_.row(i - q0_);
      } else {
        int best = known_end - 1;
        for (int j = std::max(w0, q0_); j < known_end; ++j)
          if (d_y_(i - w0, j - w0) < d_y_(i - w0, best - w0)) best = j;
        plan.row(i - w0) = plan_.row(best - q0_);
      }
    }
    plan *= 1.0 / ly;
    const int pinned = std::max(0, std::min(emitted_, w0 + ly) - w0);  // rows 0..pinned-1
    const Eigen::MatrixXd pinned_rows = plan.topRows(pinned);
    // Mask: the examples couple only to their own column, as in align(); negative ranges
    // remove their patches' columns from the window's rows.
    ot::PlanMask mask;
    if (!masked_columns_.empty() || na > 0) {
      mask = ot::PlanMask::Ones(ly + na, lx_ + na);
      for (int k : masked_columns_) mask.col(k).head(ly).setZero();
      if (na > 0) {
        mask.topRightCorner(ly, na).setZero();
        mask.bottomRows(na).setZero();
        for (int e = 0; e < na; ++e) mask(ly + e, lx_ + e) = 1;
      }
    }
    std::vector<ot::FixedRow> fixed;
    for (const HardKeyframe& h : cons_.hard) {
      const int row = h.control_frame - p / 2 - w0;
      const int col = std::clamp(h.frame - p / 2, 0, lx_ - 1);
      if (row >= pinned && row < ly &&
          std::none_of(fixed.begin(), fixed.end(), [&](const auto& x) { return x.row == row; }))
        fixed.push_back({row, col});
    }
    ot::FsugwOptions fo;
    fo.alpha = opt_.alpha;
    // The coverage term asks the window's rows to spread over every original patch; a window of
    // ly < lx rows cannot, and the pull only blurs its plan (fidelity 1.15x the offline figure at
    // the full lambda on a 300-frame sine, 1.07x at this scale): scaled by the share it can cover.
    fo.lambda = opt_.lambda * std::min(1.0, static_cast<double>(ly) / lx_);
    fo.epsilon = opt_.epsilon;
    fo.iterations = so_.iterations;
    fo.record_trace = false;
    fo.threads = threads;
    const int emitted_in_window = emitted_ - w0;  // frames [w0, emitted_) are final
    // The solves in the options' precision (single for the fast schedule, as align()'s): the
    // distances, factors, cost and plan in S; blends and the kept plan in double.
    auto rounds = [&]<typename S>(const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& D_X,
                                  const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& U_X,
                                  const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>& W_X) {
      using MatS = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
      using VecS = Eigen::Matrix<S, Eigen::Dynamic, 1>;
      const MatS dy = D_Y.cast<S>();
      ot::LowRankFactors<S> f;
      ot::low_rank_symmetric<S>(dy, std::min(opt_.rank_y, ly + na), f.U_Y, f.W_Y, 12345, threads);
      f.U_X = U_X;
      f.W_X = W_X;
      VecS a(ly + na), b(lx_ + na);
      a.head(ly).setConstant(S(1) / S(ly));
      b.head(lx_).setConstant(S(1) / S(lx_));
      for (int e = 0; e < na; ++e) {
        a[ly + e] = static_cast<S>(examples_[static_cast<size_t>(e)].mass);
        b[lx_ + e] = static_cast<S>(examples_[static_cast<size_t>(e)].mass);
      }
      for (int r = 0; r < so_.rounds; ++r) {
        // The W cost from the current output, its final frames as they were emitted; among the
        // examples their original patches' distances (the rest is masked).
        Eigen::MatrixXd zp = patch::blend(plan, Z_, spec, nw, spec, threads);
        if (emitted_in_window > 0)
          zp.topRows(emitted_in_window) = rows_of(z_out_, z0_, w0, emitted_);
        MatS C = MatS::Zero(ly + na, lx_ + na);
        C.topLeftCorner(ly, lx_) =
            (patch::distances(zp, spec, Z_, spec, false, threads) / n_x_).cast<S>();
        C.bottomRightCorner(na, na) = D_X.bottomRightCorner(na, na);
        MatS init = MatS::Zero(ly + na, lx_ + na);
        init.topLeftCorner(ly, lx_) = plan.cast<S>();
        for (int e = 0; e < na; ++e) init(ly + e, lx_ + e) = a[ly + e];
        fo.check_distances = r == 0;
        ot::FsugwResult<S> res = ot::solve_fsugw<S>(dy, D_X, C, a, b, fo, &init,
                                                    mask.size() > 0 ? &mask : nullptr, fixed, &f);
        if (res.status == ot::FsugwStatus::InvalidInput ||
            res.status == ot::FsugwStatus::NumericalIssue || res.plan.size() == 0) {
          fail(res.status == ot::FsugwStatus::InvalidInput ? AlignStatus::InvalidInput
                                                           : AlignStatus::NumericalIssue,
               "step at control frame " + std::to_string(n_) + ": " + res.message);
          return false;
        }
        plan = res.plan.topLeftCorner(ly, lx_).template cast<double>();
        plan.topRows(pinned) = pinned_rows;  // rows under emitted frames stay as they were
      }
      return true;
    };
    const bool ok = opt_.single_precision()
                        ? (na > 0 ? rounds(D_Xaf_, U_Xaf_, W_Xaf_) : rounds(D_Xf_, U_Xf_, W_Xf_))
                        : (na > 0 ? rounds(D_Xa_, U_Xa_, W_Xa_) : rounds(D_X_, U_X_, W_X_));
    if (!ok) return false;
  }
  // Rows normalised to 1 for the next step's start.
  Eigen::MatrixXd rows = plan;
  for (Eigen::Index i = 0; i < rows.rows(); ++i) {
    const double s = rows.row(i).sum();
    if (s > 0.0) rows.row(i) /= s;
  }
  plan_ = std::move(rows);
  q0_ = w0;
  if (solve_only || target <= emitted_) {
    ++steps_;
    return true;
  }

  // The new final frames [emitted_, target): blended from rows that are now all pinned.
  Eigen::MatrixXd xp = patch::blend(plan, X_, spec, nw, spec, threads);
  Eigen::MatrixXd zp = patch::blend(plan, Z_, spec, nw, spec, threads);
  const bool carrying = carried_.size() > 0;
  Eigen::MatrixXd cp = carrying ? patch::blend(plan, carried_, spec, nw, spec) : Eigen::MatrixXd();
  for (const HardKeyframe& h : cons_.hard) {
    const int row = h.control_frame - p / 2 - w0;
    const int col = std::clamp(h.frame - p / 2, 0, lx_ - 1);
    if (row < 0 || row >= ly || row + w0 + p - 1 < emitted_) continue;
    for (int t = 0; t < p; ++t) {
      if (row + t + w0 < emitted_) continue;
      xp.row(row + t) = X_.row(col + t);
      zp.row(row + t) = Z_.row(col + t);
      if (carrying) cp.row(row + t) = carried_.row(col + t);
    }
  }
  if (carrying) append_rows(pending_carried_, cp.middleRows(emitted_ - w0, target - emitted_));
  append_rows(pending_, xp.middleRows(emitted_ - w0, target - emitted_));
  append_rows(z_out_, zp.middleRows(emitted_ - w0, target - emitted_));
  if (z_out_.rows() == target - emitted_) z0_ = emitted_;
  emitted_ = target;
  ++steps_;
  // The next step's window starts at or after n_ + 1 - window.
  trim(std::max(0, n_ + 1 - so_.window));
  return true;
}

}  // namespace mamm::align
