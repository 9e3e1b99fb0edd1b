#include "mamm/align/align.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>

#include "examples.hpp"
#include "mamm/align/metrics.hpp"
#include "mamm/ot/low_rank.hpp"
#include "mamm/ot/solve_fsugw.hpp"
#include "mamm/patch/patches.hpp"
#include "normaliser.hpp"
#include "principal_coordinates.hpp"

namespace mamm::align {
namespace {

using Clock = std::chrono::steady_clock;
using patch::PatchSpec;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Maps a frame of a sequence of `from` frames to the nearest frame of its resampling to `to`
// frames (align_corners = false, as resample_frames).
int map_frame(int f, int from, int to) {
  const double pos = (f + 0.5) * to / static_cast<double>(from) - 0.5;
  return std::clamp(static_cast<int>(std::lround(pos)), 0, to - 1);
}

// Where a library's clips lie at one stage of the pyramid. X holds the clips one after another
// (Constraints::clips: frame counts in X's order); each stage resamples every clip on its own, to
// a length in proportion to the clip's (round(n_c len / N), at least one patch, at most n_c), so
// the stage's original is the clips' resamplings stacked and has total() frames (len itself for
// a single clip). No clips given: one clip of all of X, and every mapping below is exactly the
// single-clip one (map_frame over the whole sequence, patch_at clamped to the whole sequence).
struct StageClips {
  std::vector<int> x_first, x_frames;  // each clip's first frame and frame count in X
  std::vector<int> first, frames;      // the same at the stage

  StageClips(const std::vector<int>& clips, int fx, int len, int patch) {
    if (clips.size() <= 1) {
      x_first = first = {0};
      x_frames = {fx};
      frames = {len};
      return;
    }
    int at_x = 0, at = 0;
    for (const int n : clips) {
      const int l = static_cast<int>(std::lround(static_cast<double>(n) * len / fx));
      const int c = std::clamp(l, std::min(n, patch), n);
      x_first.push_back(at_x);
      x_frames.push_back(n);
      first.push_back(at);
      frames.push_back(c);
      at_x += n;
      at += c;
    }
  }
  int count() const { return static_cast<int>(frames.size()); }
  int total() const { return first.back() + frames.back(); }
  // The clip holding frame f of X.
  int clip_of(int f) const {
    const auto it = std::upper_bound(x_first.begin(), x_first.end(), f);
    return std::max(0, static_cast<int>(it - x_first.begin()) - 1);
  }
  // Frame f of X at the stage: the nearest frame of its clip's resampling.
  int map(int f) const {
    const int c = clip_of(f);
    return first[c] + map_frame(f - x_first[c], x_frames[c], frames[c]);
  }
  // The stage patch centred at X frame f (at the stage), kept inside f's clip.
  int patch_at(int f, const PatchSpec& spec) const {
    const int c = clip_of(f);
    const int g = map(f);
    if (count() == 1) return spec.patch_at(g, frames[0]);
    return std::clamp(g - spec.size / 2, first[c], first[c] + frames[c] - spec.size);
  }
  // X resampled clip by clip: total() by X.cols().
  Eigen::MatrixXd resample(const Eigen::MatrixXd& X) const {
    if (count() == 1) return resample_frames(X, frames[0], false);
    Eigen::MatrixXd out(total(), X.cols());
    for (int c = 0; c < count(); ++c) {
      out.middleRows(first[c], frames[c]) =
          resample_frames(X.middleRows(x_first[c], x_frames[c]), frames[c], false);
    }
    return out;
  }
};

// Everything one stage's solves share: the stage's sequences, distances and constraint hooks.
struct StageProblem {
  Eigen::MatrixXd Xk, Yk;  // stage-length original and control frames
  PatchSpec spec_x, spec_y;
  int lx = 0, ly = 0, ne = 0;  // original patches, control patches, soft-keyframe examples
  double n_x = 1.0;            // D_X's normaliser (also scales the W cost)
  Eigen::MatrixXd D_X, D_Y;    // (lx+ne)^2 and (ly+ne)^2, normalised
  Eigen::MatrixXd C_examples;  // ne x ne W cost among the examples
  Eigen::VectorXd a, b;
  ot::PlanMask mask;  // empty when there is nothing to mask
  std::vector<ot::FixedRow> fixed;
  std::vector<std::pair<int, int>> hard_patches;  // (output patch, original patch)
};

StageProblem make_stage(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, int len_x, int len_y,
                        const AlignOptions& opt, const Constraints& cons) {
  StageProblem s;
  const StageClips clips(cons.clips, static_cast<int>(X.rows()), len_x, opt.patch);
  len_x = clips.total();  // the pyramid's length for one clip; the clips' sum for a library
  s.Xk = clips.resample(X);
  s.Yk = resample_frames(Y, len_y, opt.loop);
  s.spec_x = PatchSpec{opt.patch, false};
  s.spec_y = PatchSpec{opt.patch, opt.loop};
  s.lx = s.spec_x.count(len_x);
  s.ly = s.spec_y.count(len_y);
  s.ne = static_cast<int>(cons.soft.size());
  const int fy = static_cast<int>(Y.rows());

  // Each side's distances by column chunks on the threads (the control's are the larger).
  const Eigen::MatrixXd dx = patch::self_distances(s.Xk, s.spec_x, opt.thread_count());
  const Eigen::MatrixXd dy = patch::self_distances(s.Yk, s.spec_y, opt.thread_count());
  s.n_x = normaliser(dx, opt.normalize);
  const double n_y = normaliser(dy, opt.normalize);

  // Soft keyframes (ALGORITHM.md §5): example patches appended to both sides (examples.hpp).
  std::vector<int> ex_col(s.ne);
  Eigen::MatrixXd py, ye;  // the control's patches, the examples' (ne by p·dims)
  if (s.ne > 0) {
    py = patch::extract(s.Yk, s.spec_y);
    ye.resize(s.ne, py.cols());
    for (int e = 0; e < s.ne; ++e) {
      const SoftKeyframe& k = cons.soft[e];
      ex_col[e] = clips.patch_at(k.frame, s.spec_x);
      if (k.control_frame >= 0) {
        ye.row(e) = py.row(s.spec_y.patch_at(map_frame(k.control_frame, fy, len_y), len_y));
      } else {
        ye.row(e) = k.control_value.transpose().replicate(1, opt.patch);
      }
    }
  }
  s.D_X = with_example_columns(dx / s.n_x, ex_col);
  s.D_Y = with_example_patches(dy, py, ye, n_y);
  s.C_examples = s.D_X.bottomRightCorner(s.ne, s.ne);
  s.a.resize(s.ly + s.ne);
  s.b.resize(s.lx + s.ne);
  s.a.head(s.ly).setConstant(1.0 / s.ly);
  s.b.head(s.lx).setConstant(1.0 / s.lx);
  for (int e = 0; e < s.ne; ++e) {
    s.a[s.ly + e] = cons.soft[e].weight / s.ne;
    s.b[s.lx + e] = cons.soft[e].weight / s.ne;
  }

  // Mask: examples couple only to their own example column; negative keyframes remove columns,
  // and so do a library's patches that span two clips.
  if (s.ne > 0 || !cons.negative.empty() || clips.count() > 1) {
    s.mask = ot::PlanMask::Ones(s.ly + s.ne, s.lx + s.ne);
    if (s.ne > 0) {
      s.mask.topRightCorner(s.ly, s.ne).setZero();
      s.mask.bottomLeftCorner(s.ne, s.lx).setZero();
      s.mask.bottomRightCorner(s.ne, s.ne).setZero();
      for (int e = 0; e < s.ne; ++e) s.mask(s.ly + e, s.lx + e) = 1;
    }
    for (const NegativeKeyframe& n : cons.negative) {
      const int f0 = clips.map(n.first);
      const int f1 = clips.map(n.last);
      // Patch k covers frames k .. k+p-1: it overlaps [f0, f1] when k <= f1 and k+p-1 >= f0.
      const int k0 = std::max(0, f0 - opt.patch + 1);
      const int k1 = std::min(s.lx - 1, f1);
      for (int k = k0; k <= k1; ++k) s.mask.col(k).head(s.ly).setZero();
    }
    // Patch k spans the boundary before clip c (first frame g) when k < g <= k + p - 1.
    for (int c = 1; c < clips.count(); ++c) {
      const int g = clips.first[c];
      for (int k = std::max(0, g - opt.patch + 1); k < g && k < s.lx; ++k)
        s.mask.col(k).head(s.ly).setZero();
    }
  }
  for (const HardKeyframe& h : cons.hard) {
    const int row = s.spec_y.patch_at(map_frame(h.control_frame, fy, len_y), len_y);
    const int col = clips.patch_at(h.frame, s.spec_x);
    if (std::none_of(s.hard_patches.begin(), s.hard_patches.end(),
                     [&](const auto& p) { return p.first == row; })) {
      s.hard_patches.emplace_back(row, col);
      s.fixed.push_back({row, col});
    }
  }
  return s;
}

template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// Blends the ordinary block of a plan into output frames (Xk: the stage's original frames in the
// plan's precision) and pins the hard keyframes' frames to `pins` (the stage's original frames
// in double; s.Xk when null).
template <typename S>
Eigen::MatrixXd blend_stage(const StageProblem& s, const Mat<S>& Xk, const Mat<S>& plan, int len_y,
                            int threads = 1, const Eigen::MatrixXd* pins = nullptr) {
  Eigen::MatrixXd out;
  if constexpr (std::is_same_v<S, double>) {
    out = patch::blend(plan.topLeftCorner(s.ly, s.lx), Xk, s.spec_x, len_y, s.spec_y, threads);
  } else {
    // Without examples the plan is its ordinary block: blended in place, no 3 MB copy per round.
    const bool whole = plan.rows() == s.ly && plan.cols() == s.lx;
    const Mat<S> part = whole ? Mat<S>() : Mat<S>(plan.topLeftCorner(s.ly, s.lx));
    out = patch::blend(whole ? plan : part, Xk, s.spec_x, len_y, s.spec_y, threads)
              .template cast<double>();
  }
  const Eigen::MatrixXd& pin = pins != nullptr ? *pins : s.Xk;
  for (const auto& [row, col] : s.hard_patches) {
    for (int t = 0; t < s.spec_x.size; ++t)
      out.row(s.spec_y.frame(row, t, len_y)) = pin.row(col + t);
  }
  return out;
}

// A plan in double, each row rescaled to its marginal a (rows summed in float hold a to ~1e-6;
// rescaled in double they hold it to rounding).
template <typename S, typename Block>
Eigen::MatrixXd plan_in_double(const Block& plan, const Eigen::VectorXd& a) {
  Eigen::MatrixXd p = plan.template cast<double>();
  if constexpr (!std::is_same_v<S, double>) {
    const Eigen::VectorXd sums = p.rowwise().sum();
    Eigen::VectorXd scale(p.rows());
    for (Eigen::Index i = 0; i < p.rows(); ++i) scale[i] = sums[i] > 0.0 ? a[i] / sums[i] : 1.0;
    p = scale.asDiagonal() * p;
  }
  return p;
}

// The solver's inputs of one stage in its precision, and the last full solve's factored plan and
// warm start (the fast schedule's reuse rounds).
template <typename S>
struct SolverInputs {
  Mat<S> D_Y, D_X, Xk;
  Vec<S> a, b;
  ot::LowRankFactors<S> factors;
  ot::FactoredPlan<S> reuse;
  Mat<S> reuse_init;
};

// The fast schedule's low-rank factors (D_Y ~= U_Y W_Y, D_X ~= U_X W_X) are found in the solver's
// precision too.
template <typename S>
SolverInputs<S> solver_inputs(const StageProblem& s, bool fast, const AlignOptions& opt) {
  SolverInputs<S> in;
  in.D_Y = s.D_Y.cast<S>();
  in.D_X = s.D_X.cast<S>();
  in.Xk = s.Xk.cast<S>();
  in.a = s.a.cast<S>();
  in.b = s.b.cast<S>();
  if (fast) {  // each factorisation's products with D by row blocks on the threads
    ot::low_rank_symmetric<S>(in.D_X, opt.rank_x, in.factors.U_X, in.factors.W_X, 12345,
                              opt.thread_count());
    ot::low_rank_symmetric<S>(in.D_Y, opt.rank_y, in.factors.U_Y, in.factors.W_Y, 12345,
                              opt.thread_count());
  }
  return in;
}

// The W cost of the current output frames Xp against the stage's original: (ly + ne) x (lx + ne),
// patch distances / n_x, the examples' block from the stage.
template <typename S>
Mat<S> stage_cost(const StageProblem& s, const Eigen::MatrixXd& Xp, int threads) {
  Mat<S> C;
  if constexpr (std::is_same_v<S, double>) {
    C = patch::distances(Xp, s.spec_y, s.Xk, s.spec_x) / s.n_x;
  } else {
    C = patch::scaled_distances_f(Xp, s.spec_y, s.Xk, s.spec_x, 1.0 / s.n_x, threads);
  }
  if (s.ne == 0) return C;
  Mat<S> full = Mat<S>::Zero(s.ly + s.ne, s.lx + s.ne);
  full.topLeftCorner(s.ly, s.lx) = C;
  full.bottomRightCorner(s.ne, s.ne) = s.C_examples.cast<S>();
  return full;
}

// Hard keyframes' rows of a plan made exactly a_row at their original patch (as the solver pins
// them).
void pin_fixed_rows(const StageProblem& s, Eigen::MatrixXd& plan) {
  for (const ot::FixedRow& f : s.fixed) {
    plan.row(f.row).setZero();
    plan(f.row, f.column) = s.a[f.row];
  }
}

// realign(): the previous plan's rows mapped to this control's patches, with the examples' block.
Eigen::MatrixXd warm_plan_for(const StageProblem& s, const Eigen::MatrixXd& Y,
                              const WarmStart& warm, const AlignOptions& opt) {
  // The previous plan's rows mapped to this control's patches (nearest previous control patch
  // when the previous control is given, else resampled in time like frames), each row scaled
  // to its marginal a_i.
  Eigen::MatrixXd p;
  const Eigen::MatrixXd& prev_y = warm.control;
  const int prev_ly =
      prev_y.rows() >= opt.patch ? s.spec_y.count(static_cast<int>(prev_y.rows())) : 0;
  if (prev_y.cols() == Y.cols() && prev_ly == warm.plan.rows() && prev_y.allFinite()) {
    // Each new control patch takes the row of the nearest previous control patch.
    const Eigen::MatrixXd d = patch::distances(s.Yk, s.spec_y, prev_y, s.spec_y);  // ly x prev_ly
    p.resize(s.ly, warm.plan.cols());
    for (int i = 0; i < s.ly; ++i) {
      Eigen::Index best = 0;
      d.row(i).minCoeff(&best);
      if (i < prev_ly && d(i, i) <= d(i, best)) best = i;
      p.row(i) = warm.plan.row(best);
    }
  } else {
    p = warm.plan.rows() == s.ly ? warm.plan : resample_frames(warm.plan, s.ly, opt.loop);
  }
  p = p.cwiseMax(0.0);
  for (Eigen::Index i = 0; i < p.rows(); ++i) {
    const double sum = p.row(i).sum();
    if (sum > 0.0) {
      p.row(i) *= s.a[i] / sum;
    } else {
      p.row(i).setConstant(s.a[i] / static_cast<double>(p.cols()));
    }
  }
  Eigen::MatrixXd warm_plan = Eigen::MatrixXd::Zero(s.ly + s.ne, s.lx + s.ne);
  warm_plan.topLeftCorner(s.ly, s.lx) = p;
  for (int e = 0; e < s.ne; ++e) warm_plan(s.ly + e, s.lx + e) = s.a[s.ly + e];
  pin_fixed_rows(s, warm_plan);
  return warm_plan;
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
  if (static_cast<int>(lengths.size()) > stages)
    lengths.erase(lengths.begin(), lengths.end() - stages);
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

namespace {

// align() and realign(): `warm` null runs the whole pyramid; otherwise only the final stage, from
// warm->plan (already checked to have the final stage's column count), for warm->rounds rounds.
AlignResult run(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const AlignOptions& opt,
                const Constraints& cons, const ProgressCallback& progress, const WarmStart* warm) {
  const auto t_start = Clock::now();
  AlignResult res;
  auto invalid = [&](const std::string& m) {
    res.status = AlignStatus::InvalidInput;
    res.message = m;
    return res;
  };
  if (const std::string m = opt.validate(); !m.empty()) return invalid(m);
  if (X.rows() < opt.patch) {
    return invalid("the original has " + std::to_string(X.rows()) +
                   " frames, fewer than one patch of " + std::to_string(opt.patch));
  }
  if (Y.rows() < opt.patch) {
    return invalid("the control has " + std::to_string(Y.rows()) +
                   " frames, fewer than one patch of " + std::to_string(opt.patch));
  }
  if (X.cols() < 1 || Y.cols() < 1)
    return invalid("the original and the control need at least one channel");
  if (!X.allFinite()) return invalid("the original's features contain NaN or infinity");
  if (!Y.allFinite()) return invalid("the control contains NaN or infinity");
  if (const std::string m = cons.validate(static_cast<int>(X.rows()), static_cast<int>(Y.rows()),
                                          static_cast<int>(Y.cols()));
      !m.empty()) {
    return invalid(m);
  }

  for (size_t c = 0; cons.clips.size() > 1 && c < cons.clips.size(); ++c) {
    if (cons.clips[c] < opt.patch) {
      return invalid("clip " + std::to_string(c + 1) + " has " + std::to_string(cons.clips[c]) +
                     " frames, fewer than one patch of " + std::to_string(opt.patch));
    }
  }

  const std::vector<int> lx = pyramid(static_cast<int>(X.rows()), opt.stages, opt.patch);
  const std::vector<int> ly_all = pyramid(static_cast<int>(Y.rows()), opt.stages, opt.patch);
  const int stages = static_cast<int>(std::min(lx.size(), ly_all.size()));
  std::vector<int> lxs(lx.end() - stages, lx.end());
  // A library: each stage's original is its clips' resamplings (StageClips), whose lengths sum to
  // about the pyramid's; the final stage is X itself.
  for (int& l : lxs) l = StageClips(cons.clips, static_cast<int>(X.rows()), l, opt.patch).total();
  const std::vector<int> lys(ly_all.end() - stages, ly_all.end());
  const int rounds = warm ? warm->rounds : opt.rounds;
  const int first_stage = warm ? stages - 1 : 0;
  const int total_solves = warm ? rounds : stages * opt.rounds + 1;
  int solves_done = 0;

  ot::FsugwOptions so;
  so.alpha = opt.alpha;
  so.lambda = opt.lambda;
  so.epsilon = opt.epsilon;
  so.iterations = warm ? warm->iterations : opt.solver_iterations;
  so.record_trace = false;  // only each solve's final terms are reported
  so.threads = opt.thread_count();

  Eigen::MatrixXd Xp;  // current output frames
  // Fast schedule: the original's frames in their first pca_dims principal coordinates. Only
  // distances between frames enter the solver, and they barely change (ALGORITHM.md §8); the
  // output is blended from the full frames with the final plan.
  const bool fast = opt.schedule != Schedule::Exact;  // Library: Fast on the X given
  const Eigen::MatrixXd Xw = fast ? detail::principal_coordinates(X, opt.pca_dims) : X;
  const StageProblem* last_stage = nullptr;
  StageProblem final_stage;
  for (int k = first_stage; k < stages; ++k) {
    const auto t_stage = Clock::now();
    StageReport rep;
    StageProblem s = make_stage(Xw, Y, lxs[k], lys[k], opt, cons);
    rep.frames_x = lxs[k];
    rep.frames_y = lys[k];
    rep.patches_x = s.lx;
    rep.patches_y = s.ly;
    const ot::PlanMask* mask = s.mask.size() > 0 ? &s.mask : nullptr;

    // The solver's precision (float for the fast schedule by default): the stage's inputs
    // converted once; the rounds' costs, plans and blends stay in it.
    const bool f32 = opt.single_precision();
    SolverInputs<float> in_f;
    SolverInputs<double> in_d;
    if (f32) {
      in_f = solver_inputs<float>(s, fast, opt);
    } else {
      in_d = solver_inputs<double>(s, fast, opt);
    }
    bool can_reuse = false;
    bool distances_checked = false;  // D_Y and D_X are the same for every solve of the stage
    // The warm start's plan with the examples' block, once the stage is built (realign only).
    Eigen::MatrixXd warm_plan;

    // Publishes a plan: blend it into the output, keep it when it is the stage's last, report
    // progress.
    auto publish = [&]<typename S>(SolverInputs<S>& in, const Mat<S>& plan, int round) -> bool {
      // The fast schedule blends the final output from the full frames after the last round.
      if (!(fast && k == stages - 1 && round == rounds - 1))
        Xp = blend_stage<S>(s, in.Xk, plan, lys[k], so.threads);
      if (round == rounds - 1)
        res.plan = plan_in_double<S>(plan.topLeftCorner(s.ly, s.lx), s.a.head(s.ly));
      ++solves_done;
      if (progress &&
          !progress({k, stages, round, rounds, static_cast<double>(solves_done) / total_solves})) {
        res.status = AlignStatus::Cancelled;
        res.message = "cancelled";
        return false;
      }
      return true;
    };

    auto solve = [&]<typename S>(SolverInputs<S>& in, const ot::FsugwOptions& stage_options,
                                 const Mat<S>& C, int round) -> bool {
      ot::FsugwOptions o = stage_options;
      o.check_distances = !distances_checked;
      Mat<S> init;
      if (warm_plan.size() > 0) init = warm_plan.cast<S>();
      ot::FsugwResult<S> r =
          ot::solve_fsugw<S>(in.D_Y, in.D_X, C, in.a, in.b, o, init.size() > 0 ? &init : nullptr,
                             mask, s.fixed, fast ? &in.factors : nullptr);
      warm_plan.resize(0, 0);  // only the first solve starts from it
      distances_checked = true;
      res.gw_evaluations += r.iterations;
      rep.gw_evaluations += r.iterations;
      ++rep.solves;
      if (r.status == ot::FsugwStatus::InvalidInput ||
          r.status == ot::FsugwStatus::NumericalIssue || r.plan.size() == 0) {
        res.status = r.status == ot::FsugwStatus::InvalidInput ? AlignStatus::InvalidInput
                                                               : AlignStatus::NumericalIssue;
        res.message = "stage " + std::to_string(k + 1) + ": " + r.message;
        return false;
      }
      rep.terms = r.final;
      if (fast && o.alpha < 1.0 && !r.factored.empty()) {
        in.reuse = std::move(r.factored);
        in.reuse_init = std::move(init);
        can_reuse = true;
      }
      return publish(in, r.plan, round);
    };

    // A reuse round: the last full solve's plan for the new W cost. log T_n is linear in the cost
    // (ALGORITHM.md §3: the cost enters every step's smooth term as kappa (1 - alpha) C), so the
    // factored plan with C replaced is log T_n - gamma (C - C_n), gamma = s kappa (1 - alpha)
    // sum_t (1 - s eps)^t, projected onto the rows: the plan corrected exactly for the change of
    // the cost, with no GW evaluation.
    auto reuse = [&]<typename S>(SolverInputs<S>& in, const Mat<S>& C, int round) -> bool {
      Mat<S> plan = ot::plan_from_factors<S>(in.reuse, in.factors.W_X, C, in.a,
                                             in.reuse_init.size() > 0 ? &in.reuse_init : nullptr,
                                             mask, s.fixed, so.threads);
      // x * 0 sums to 0 exactly when every entry is finite (vectorised; allFinite is not).
      if (plan.size() == 0 || !std::isfinite((plan.array() * S(0)).sum())) {
        res.status = AlignStatus::NumericalIssue;
        res.message =
            "stage " + std::to_string(k + 1) + ": the reused plan has a row with no finite entry";
        return false;
      }
      ++rep.solves;
      return publish(in, plan, round);
    };

    // The rounds of the stage (ALGORITHM.md §4): cost from the current output, solve or reuse,
    // blend.
    auto rounds_in = [&]<typename S>(SolverInputs<S>& in) -> bool {
      if (warm) {
        warm_plan = warm_plan_for(s, Y, *warm, opt);
        Xp = blend_stage<double>(s, s.Xk, warm_plan, lys[k]);
      } else if (k == 0) {
        // The GW-only start: structure first, no fidelity term (paper: "minimizing only L_GW").
        ot::FsugwOptions gw_only = so;
        gw_only.alpha = 1.0;
        if (!solve(in, gw_only, Mat<S>(), -1)) return false;
      } else {
        Xp = resample_frames(Xp, lys[k], opt.loop);
      }
      for (int r = 0; r < rounds; ++r) {
        const Mat<S> C = stage_cost<S>(s, Xp, so.threads);
        const bool full = !fast || (k < 2 && !warm) || r % 3 == 0 || !can_reuse;
        if (!(full ? solve(in, so, C, r) : reuse(in, C, r))) return false;
      }
      return true;
    };
    if (!(f32 ? rounds_in(in_f) : rounds_in(in_d))) return res;
    rep.seconds = seconds_since(t_stage);
    res.stages.push_back(rep);
    if (k == stages - 1) {
      final_stage = std::move(s);
      last_stage = &final_stage;
    }
  }
  if (fast && last_stage != nullptr) {
    // The output from the full original frames (the last stage is at the original's length, so
    // they are X itself; no copy of the stage, whose D_X and D_Y are tens of MB in the paper's
    // case). The blend reads only the plan's ordinary block.
    const Eigen::MatrixXd resampled =
        lxs.back() == X.rows() ? Eigen::MatrixXd() : resample_frames(X, lxs.back(), false);
    const Eigen::MatrixXd& full = lxs.back() == X.rows() ? X : resampled;
    if (lxs.back() == X.rows() && quality_through_weights(X)) {
      // The frame weights kept (align::quality's distances come from them): blend_stage's
      // arithmetic, the hard keyframes' frames as one-hot rows of F (exactly their frames).
      const StageProblem& s = *last_stage;
      Eigen::MatrixXd F = patch::blend_weights(res.plan, static_cast<int>(X.rows()), s.spec_x,
                                               lys.back(), s.spec_y, so.threads);
      for (const auto& [row, col] : s.hard_patches) {
        for (int t = 0; t < s.spec_x.size; ++t) {
          auto r = F.row(s.spec_y.frame(row, t, lys.back()));
          r.setZero();
          r[col + t] = 1.0;
        }
      }
      Xp = patch::blend_product(F, X, so.threads);
      res.output_weights = std::move(F);
    } else {
      Xp = blend_stage<double>(*last_stage, full, res.plan, lys.back(), so.threads, &full);
    }
  }
  res.output = Xp;
  res.seconds = seconds_since(t_start);
  res.status = AlignStatus::Success;
  res.warm_started = warm != nullptr;
  res.message = "aligned " + std::to_string(X.rows()) + " original frames to " +
                std::to_string(Y.rows()) + " control frames in " +
                (warm ? std::to_string(rounds) + " warm-started rounds at the final stage"
                      : std::to_string(stages) + " stages");
  return res;
}

}  // namespace

AlignResult align(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const AlignOptions& opt,
                  const Constraints& cons, const ProgressCallback& progress) {
  return run(X, Y, opt, cons, progress, nullptr);
}

AlignResult realign(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y, const WarmStart& warm,
                    const AlignOptions& opt, const Constraints& cons,
                    const ProgressCallback& progress) {
  std::string why;
  if (warm.rounds < 1 || warm.rounds > 1000) {
    AlignResult res;
    res.message =
        "warm start rounds must be from 1 to 1000 (got " + std::to_string(warm.rounds) + ")";
    return res;
  }
  if (warm.iterations < 1 || warm.iterations > 10000) {
    AlignResult res;
    res.message = "warm start iterations must be from 1 to 10000 (got " +
                  std::to_string(warm.iterations) + ")";
    return res;
  }
  const int patches_x = PatchSpec{opt.patch, false}.count(static_cast<int>(X.rows()));
  if (warm.plan.size() == 0) {
    why = "no previous plan";
  } else if (warm.plan.cols() != patches_x) {
    why = "the previous plan has " + std::to_string(warm.plan.cols()) +
          " columns, the original has " + std::to_string(patches_x) + " patches";
  } else if (!warm.plan.allFinite() || warm.plan.minCoeff() < 0.0) {
    why = "the previous plan has negative or non-finite entries";
  } else if (!(warm.plan.sum() > 0.0)) {
    why = "the previous plan is all zero";
  }
  AlignResult res = run(X, Y, opt, cons, progress, why.empty() ? &warm : nullptr);
  res.warm_message = why.empty() ? "started from the previous plan" : "full alignment: " + why;
  return res;
}

}  // namespace mamm::align
