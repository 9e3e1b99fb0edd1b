#include "mamm/align/library_select.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "mamm/align/align.hpp"
#include "mamm/ot/solve_fsugw.hpp"
#include "mamm/patch/patches.hpp"
#include "normaliser.hpp"
#include "parallel/workers.hpp"
#include "principal_coordinates.hpp"

namespace mamm::align {
namespace {

using Clock = std::chrono::steady_clock;

// Frames [first, end) of X: a clip, or the part of one between negative ranges.
struct Piece {
  int first = 0, end = 0;
};

// The usable pieces: each clip minus the negative ranges' frames, pieces of >= min_len frames.
std::vector<Piece> usable_pieces(int fx, const std::vector<int>& clips,
                                 const std::vector<NegativeKeyframe>& negative, int min_len) {
  std::vector<char> banned(static_cast<size_t>(fx), 0);
  for (const NegativeKeyframe& n : negative) {
    std::fill(banned.begin() + std::clamp(n.first, 0, fx),
              banned.begin() + std::clamp(n.last + 1, 0, fx), 1);
  }
  const std::vector<int> sizes = clips.size() > 1 ? clips : std::vector<int>{fx};
  std::vector<Piece> out;
  int at = 0;
  for (const int n : sizes) {
    const int end = at + n;
    for (int f = at; f < end;) {
      while (f < end && banned[static_cast<size_t>(f)]) ++f;
      int g = f;
      while (g < end && !banned[static_cast<size_t>(g)]) ++g;
      if (g - f >= min_len) out.push_back({f, g});
      f = g;
    }
    at = end;
  }
  return out;
}

// Squared Euclidean distances between the rows of P (n x d, squared norms pn) and of C (k x d,
// cn): n x k, clamped at 0.
Eigen::MatrixXd squared_distances(const Eigen::MatrixXd& P, const Eigen::VectorXd& pn,
                                  const Eigen::MatrixXd& C, const Eigen::VectorXd& cn) {
  Eigen::MatrixXd d = -2.0 * (P * C.transpose());
  d.colwise() += pn;
  d.rowwise() += cn.transpose();
  return d.cwiseMax(0.0);
}

// A uniform double in [0, 1) from the generator's top 53 bits (the same on every library).
double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Each candidate's nearest centroid and squared distance to it (lowest index on a tie), by fixed
// chunks of candidates on the workers: the same for any thread count. PT holds one candidate per
// column (D x n), CT one centroid per column; the distance products in single precision (the
// assignment needs the order of distances, not their digits).
void assign(const Eigen::MatrixXf& PT, const Eigen::VectorXf& pn, const Eigen::MatrixXd& CT,
            parallel::Workers& workers, std::vector<int>& label, Eigen::VectorXd& dist) {
  constexpr int kChunk = 2048;
  const int n = static_cast<int>(PT.cols());
  const Eigen::MatrixXf Cf = CT.cast<float>();
  const Eigen::VectorXf cn = Cf.colwise().squaredNorm().transpose();
  label.assign(static_cast<size_t>(n), 0);
  dist.resize(n);
  workers.run((n + kChunk - 1) / kChunk, [&](int task, int) {
    const int r0 = task * kChunk, cols = std::min(kChunk, n - r0);
    // k x cols: column i holds candidate r0 + i's squared distances to the centroids.
    Eigen::MatrixXf d = -2.0f * (Cf.transpose() * PT.middleCols(r0, cols));
    d.colwise() += cn;
    d.rowwise() += pn.segment(r0, cols).transpose();
    for (int i = 0; i < cols; ++i) {
      Eigen::Index best = 0;
      dist[r0 + i] = std::max(0.0f, d.col(i).minCoeff(&best));
      label[static_cast<size_t>(r0 + i)] = static_cast<int>(best);
    }
  });
}

// k-means++ seeding on an evenly spaced subsample of the candidates (8 per cluster: the seeding
// is K passes over its points, so over all of them it would cost as much as K/8 Lloyd rounds'
// data traffic each), then Lloyd rounds on all of them. An emptied cluster keeps its centroid.
// PT: D x n, one candidate per column. Returns the centroids, k x D.
Eigen::MatrixXd kmeans(const Eigen::MatrixXf& PT, int k, int rounds, parallel::Workers& workers,
                       std::vector<int>& label, Eigen::VectorXd& dist,
                       const std::function<void()>& check) {
  const int n = static_cast<int>(PT.cols());
  const Eigen::Index D = PT.rows();
  const int m = std::min(n, 8 * k);
  Eigen::MatrixXd S(D, m);  // the subsample, one per column
  for (int i = 0; i < m; ++i)
    S.col(i) = PT.col(static_cast<int>(static_cast<std::int64_t>(i) * n / m)).cast<double>();
  std::mt19937_64 rng(20261217);
  Eigen::MatrixXd CT(D, k);
  std::vector<char> taken(static_cast<size_t>(m), 0);
  int first = static_cast<int>(rng() % static_cast<std::uint64_t>(m));
  CT.col(0) = S.col(first);
  taken[static_cast<size_t>(first)] = 1;
  Eigen::VectorXd mind = (S.colwise() - CT.col(0)).colwise().squaredNorm().transpose();
  for (int c = 1; c < k; ++c) {
    const double total = mind.sum();
    int pick = -1;
    if (total > 0.0) {
      const double r = uniform(rng) * total;
      double acc = 0.0;
      for (int i = 0; i < m; ++i) {
        acc += mind[i];
        if (acc > r && mind[i] > 0.0) {
          pick = i;
          break;
        }
      }
    }
    if (pick < 0) {  // every point sits on a centroid (or rounding at the end): the next untaken
      for (int i = 0; i < m && pick < 0; ++i)
        if (!taken[static_cast<size_t>(i)]) pick = i;
      if (pick < 0) pick = c % m;
    }
    taken[static_cast<size_t>(pick)] = 1;
    CT.col(c) = S.col(pick);
    mind = mind.cwiseMin((S.colwise() - CT.col(c)).colwise().squaredNorm().transpose());
  }
  const Eigen::VectorXf pn = PT.colwise().squaredNorm().transpose();
  for (int r = 0; r < rounds; ++r) {
    check();
    assign(PT, pn, CT, workers, label, dist);
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(D, k);
    std::vector<int> count(static_cast<size_t>(k), 0);
    for (int i = 0; i < n; ++i) {
      sum.col(label[static_cast<size_t>(i)]) += PT.col(i).cast<double>();
      ++count[static_cast<size_t>(label[static_cast<size_t>(i)])];
    }
    for (int c = 0; c < k; ++c) {
      if (count[static_cast<size_t>(c)] > 0) CT.col(c) = sum.col(c) / count[static_cast<size_t>(c)];
    }
  }
  assign(PT, pn, CT, workers, label, dist);
  return CT.transpose();
}

// The output patches (ly x p d, frame-major) of a plan over the representatives: each row's blend
// of the centroids, folded into frames (the mean of the patches covering each) and cut again.
Eigen::MatrixXd blended_patches(const Eigen::MatrixXd& plan, const Eigen::MatrixXd& C,
                                const patch::PatchSpec& spec, int frames, int d) {
  const int ly = static_cast<int>(plan.rows());
  Eigen::MatrixXd O = plan * C;  // ly x p d
  for (int i = 0; i < ly; ++i) {
    const double s = plan.row(i).sum();
    if (s > 0.0) O.row(i) /= s;
  }
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(frames, d);
  Eigen::VectorXd covered = Eigen::VectorXd::Zero(frames);
  for (int i = 0; i < ly; ++i) {
    for (int t = 0; t < spec.size; ++t) {
      const int f = spec.frame(i, t, frames);
      F.row(f) += O.row(i).segment(static_cast<Eigen::Index>(t) * d, d);
      covered[f] += 1.0;
    }
  }
  for (int f = 0; f < frames; ++f) {
    if (covered[f] > 0.0) F.row(f) /= covered[f];
  }
  return patch::extract(F, spec);
}

}  // namespace

std::string SelectOptions::validate(int patch) const {
  std::ostringstream msg;
  auto bad = [&](const std::string& text) { msg << (msg.tellp() > 0 ? "; " : "") << text; };
  if (budget < 2 * (patch + 1))
    bad("budget must be at least " + std::to_string(2 * (patch + 1)) + " frames");
  if (stride < 1) bad("stride must be >= 1");
  if (max_candidates < 1) bad("max_candidates must be >= 1");
  if (clusters < 1) bad("clusters must be >= 1");
  if (kmeans_rounds < 0) bad("kmeans_rounds must be >= 0");
  if (coarse_solves < 1) bad("coarse_solves must be >= 1");
  if (coarse_frames < patch + 1) bad("coarse_frames must be at least " + std::to_string(patch + 1));
  if (!(row_mass > 0.0 && row_mass <= 1.0)) bad("row_mass must be in (0, 1]");
  if (row_clusters < 1) bad("row_clusters must be >= 1");
  if (widen < -1) bad("widen must be >= 0, or -1 for the patch size");
  if (threads < 1 || threads > 64) bad("threads must be from 1 to 64");
  return msg.str();
}

int Selection::segment_of(int f) const {
  const auto it = std::upper_bound(segments.begin(), segments.end(), f,
                                   [](int v, const Segment& s) { return v < s.first; });
  if (it == segments.begin()) return -1;
  const int s = static_cast<int>(it - segments.begin()) - 1;
  return f < segments[static_cast<size_t>(s)].first + segments[static_cast<size_t>(s)].frames ? s
                                                                                              : -1;
}

Selection select_library(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Y,
                         const AlignOptions& opt, const Constraints& cons,
                         const SelectOptions& sel) {
  const auto t0 = Clock::now();
  if (const std::string m = opt.validate(); !m.empty()) throw std::invalid_argument(m);
  if (const std::string m = sel.validate(opt.patch); !m.empty())
    throw std::invalid_argument("library selection: " + m);
  const int fx = static_cast<int>(X.rows());
  const int p = opt.patch, half = p / 2;
  if (const std::string m =
          cons.validate(fx, static_cast<int>(Y.rows()), static_cast<int>(Y.cols()));
      !m.empty()) {
    throw std::invalid_argument(m);
  }
  // Between passes: the caller may cancel.
  const std::function<void()> check = [&sel] {
    if (sel.keep_going && !sel.keep_going()) throw SelectionCancelled();
  };
  const std::vector<Piece> pieces = usable_pieces(fx, cons.clips, cons.negative, p + 1);
  if (pieces.empty()) {
    throw std::invalid_argument("the library has no " + std::to_string(p + 1) +
                                " consecutive usable frames inside one clip");
  }
  auto piece_of = [&](int f) -> int {
    const auto it = std::upper_bound(pieces.begin(), pieces.end(), f,
                                     [](int v, const Piece& q) { return v < q.first; });
    if (it == pieces.begin()) return -1;
    const int q = static_cast<int>(it - pieces.begin()) - 1;
    return f < pieces[static_cast<size_t>(q)].end ? q : -1;
  };
  int usable = 0;
  for (const Piece& q : pieces) usable += q.end - q.first;

  Selection out;
  std::vector<char> chosen(static_cast<size_t>(fx), 0);
  int frames = 0;
  // Marks frames [lo, hi] of piece q; returns how many were new.
  auto mark = [&](int q, int lo, int hi) {
    const Piece& piece = pieces[static_cast<size_t>(q)];
    lo = std::max(lo, piece.first);
    hi = std::min(hi, piece.end - 1);
    int added = 0;
    for (int f = lo; f <= hi; ++f) {
      if (!chosen[static_cast<size_t>(f)]) {
        chosen[static_cast<size_t>(f)] = 1;
        ++added;
      }
    }
    frames += added;
    return added;
  };
  const int widen = sel.widen < 0 ? p : sel.widen;

  if (usable <= sel.budget) {
    for (size_t q = 0; q < pieces.size(); ++q)
      mark(static_cast<int>(q), pieces[q].first, pieces[q].end - 1);
  } else {
    // What the keyframes need: their patches, widened as members are.
    auto need = [&](int f, const std::string& what) {
      const int q = piece_of(f);
      if (q < 0) {
        throw std::invalid_argument(what + ": frame " + std::to_string(f) +
                                    " lies in a negative range (or a piece of a clip shorter "
                                    "than two patches between them)");
      }
      mark(q, f - half - widen, f + half + widen);
    };
    for (size_t i = 0; i < cons.hard.size(); ++i)
      need(cons.hard[i].frame, "hard keyframe " + std::to_string(i + 1));
    for (size_t i = 0; i < cons.soft.size(); ++i)
      need(cons.soft[i].frame, "soft keyframe " + std::to_string(i + 1));

    // Candidates: patch starts at the stride in each piece (its last start too).
    int stride = sel.stride;
    long long starts = 0;
    for (const Piece& q : pieces) starts += q.end - q.first - p + 1;
    if (starts > sel.max_candidates)
      stride = std::max(stride,
                        static_cast<int>((starts + sel.max_candidates - 1) / sel.max_candidates));
    std::vector<int> start, start_piece;
    for (size_t q = 0; q < pieces.size(); ++q) {
      const int last = pieces[q].end - p;
      for (int s = pieces[q].first; s <= last; s += stride) {
        start.push_back(s);
        start_piece.push_back(static_cast<int>(q));
      }
      if ((last - pieces[q].first) % stride != 0) {
        start.push_back(last);
        start_piece.push_back(static_cast<int>(q));
      }
    }
    const int n = static_cast<int>(start.size());
    // The frames in principal coordinates: the axes from at most kSample evenly spaced frames,
    // every frame projected by chunks on the workers (no centred copy of the whole library), one
    // frame per column of ZT.
    constexpr int kSample = 16384, kRows = 4096;
    parallel::Workers workers(sel.threads);
    const int samples = std::min(fx, kSample);
    Eigen::MatrixXd sample(samples, X.cols());
    for (int i = 0; i < samples; ++i)
      sample.row(i) = X.row(static_cast<int>(static_cast<std::int64_t>(i) * fx / samples));
    Eigen::RowVectorXd mean;
    const Eigen::MatrixXd V = detail::principal_axes(sample, opt.pca_dims, mean);
    sample.resize(0, 0);
    check();
    const int d = static_cast<int>(V.cols());
    Eigen::MatrixXd ZT(d, fx);
    workers.run((fx + kRows - 1) / kRows, [&](int task, int) {
      const int r0 = task * kRows, rows = std::min(kRows, fx - r0);
      ZT.middleCols(r0, rows).noalias() =
          V.transpose() * (X.middleRows(r0, rows).rowwise() - mean).transpose();
    });
    // Flattened patches (frame-major), one per column, in single precision: half the memory and
    // traffic.
    Eigen::MatrixXf PT(static_cast<Eigen::Index>(p) * d, n);
    for (int i = 0; i < n; ++i) {
      for (int t = 0; t < p; ++t)
        PT.col(i).segment(static_cast<Eigen::Index>(t) * d, d) =
            ZT.col(start[static_cast<size_t>(i)] + t).cast<float>();
    }
    ZT.resize(0, 0);
    const int k_asked = std::min(sel.clusters, std::max(1, n / 4));  // at least ~4 members each
    std::vector<int> label;
    Eigen::VectorXd dist;
    check();
    const Eigen::MatrixXd C_all =
        kmeans(PT, k_asked, sel.kmeans_rounds, workers, label, dist, check);
    // Clusters left without members (repeated takes give many identical candidates, and k-means++
    // then seeds centroids that no candidate ends nearest to) are dropped: a representative of
    // mass 0 has no place in the marginal b.
    std::vector<int> members_of(static_cast<size_t>(k_asked), 0),
        renumber(static_cast<size_t>(k_asked), -1);
    for (int i = 0; i < n; ++i) ++members_of[static_cast<size_t>(label[static_cast<size_t>(i)])];
    int k = 0;
    for (int c = 0; c < k_asked; ++c)
      if (members_of[static_cast<size_t>(c)] > 0) renumber[static_cast<size_t>(c)] = k++;
    Eigen::MatrixXd C(k, C_all.cols());
    for (int c = 0; c < k_asked; ++c)
      if (renumber[static_cast<size_t>(c)] >= 0)
        C.row(renumber[static_cast<size_t>(c)]) = C_all.row(c);
    for (int& l : label) l = renumber[static_cast<size_t>(l)];
    Eigen::VectorXd b = Eigen::VectorXd::Zero(k);
    for (int i = 0; i < n; ++i) b[label[static_cast<size_t>(i)]] += 1.0 / n;
    out.candidates = n;
    out.clusters = k;

    // The coarse solve: the control's patches against the representatives.
    const int lyf = std::min(static_cast<int>(Y.rows()), sel.coarse_frames);
    const Eigen::MatrixXd Yc =
        lyf == Y.rows() ? Eigen::MatrixXd(Y) : resample_frames(Y, lyf, opt.loop);
    const patch::PatchSpec spec_y{p, opt.loop};
    Eigen::MatrixXd D_Y = patch::self_distances(Yc, spec_y, sel.threads);
    D_Y /= normaliser(D_Y, opt.normalize);
    const Eigen::VectorXd cn = C.rowwise().squaredNorm();
    Eigen::MatrixXd D_R = squared_distances(C, cn, C, cn).cwiseSqrt();
    D_R = (0.5 * (D_R + D_R.transpose())).eval();
    D_R.diagonal().setZero();
    const double n_r = normaliser(D_R, opt.normalize);
    D_R /= n_r;
    const int ly = static_cast<int>(D_Y.rows());
    const Eigen::VectorXd a = Eigen::VectorXd::Constant(ly, 1.0 / ly);
    ot::FsugwOptions so;
    so.alpha = 1.0;  // structure first, as the dense schedule's first solve
    so.lambda = opt.lambda;
    so.epsilon = opt.epsilon;
    so.iterations = opt.solver_iterations;
    so.record_trace = false;
    so.threads = sel.threads;
    Eigen::MatrixXd plan;
    for (int solve = 0; solve < sel.coarse_solves; ++solve) {
      check();
      Eigen::MatrixXd cost;
      if (solve > 0) {
        so.alpha = opt.alpha;
        const Eigen::MatrixXd O = blended_patches(plan, C, spec_y, lyf, d);
        const Eigen::VectorXd on = O.rowwise().squaredNorm();
        cost = squared_distances(O, on, C, cn).cwiseSqrt() / n_r;
      }
      ot::FsugwResult<double> r =
          ot::solve_fsugw<double>(D_Y, D_R, cost, a, b, so, plan.size() > 0 ? &plan : nullptr);
      if (r.plan.size() == 0 || !r.plan.allFinite()) {
        throw std::invalid_argument("library selection: the coarse solve failed: " + r.message);
      }
      plan = std::move(r.plan);
    }

    // Scores: each row's largest clusters, until row_mass of its mass or row_clusters of them.
    Eigen::VectorXd score = Eigen::VectorXd::Zero(k);
    std::vector<int> order(static_cast<size_t>(k));
    for (int i = 0; i < ly; ++i) {
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(),
                       [&](int u, int v) { return plan(i, u) > plan(i, v); });
      const double row = plan.row(i).sum();
      double acc = 0.0;
      for (int j = 0; j < k && j < sel.row_clusters && acc < sel.row_mass * row; ++j) {
        const int c = order[static_cast<size_t>(j)];
        score[c] += plan(i, c);
        acc += plan(i, c);
      }
    }
    // Members of each cluster, nearest to its centroid first.
    std::vector<std::vector<int>> members(static_cast<size_t>(k));
    for (int i = 0; i < n; ++i)
      members[static_cast<size_t>(label[static_cast<size_t>(i)])].push_back(i);
    for (auto& m : members) {
      std::stable_sort(m.begin(), m.end(), [&](int u, int v) { return dist[u] < dist[v]; });
    }
    std::vector<int> ranked;
    for (int c = 0; c < k; ++c)
      if (score[c] > 0.0 && !members[static_cast<size_t>(c)].empty()) ranked.push_back(c);
    std::stable_sort(ranked.begin(), ranked.end(),
                     [&](int u, int v) { return score[u] > score[v]; });
    double total = 0.0;
    for (const int c : ranked) total += score[c];
    std::vector<size_t> next(static_cast<size_t>(k), 0);
    auto add_member = [&](int c) {
      const int i = members[static_cast<size_t>(c)][next[static_cast<size_t>(c)]++];
      const int s = start[static_cast<size_t>(i)];
      return mark(start_piece[static_cast<size_t>(i)], s - widen, s + p - 1 + widen);
    };
    // Pass 1: each ranked cluster its share of the budget left, in score order.
    const int left = std::max(0, sel.budget - frames);
    for (const int c : ranked) {
      if (frames >= sel.budget) break;
      const double quota = left * score[c] / total;
      int added = 0;
      while (frames < sel.budget &&
             next[static_cast<size_t>(c)] < members[static_cast<size_t>(c)].size() &&
             (added == 0 || added < quota)) {
        added += add_member(c);
      }
    }
    // Pass 2: what is left, one member per ranked cluster in turn.
    for (bool any = true; any && frames < sel.budget;) {
      any = false;
      for (const int c : ranked) {
        if (frames >= sel.budget) break;
        if (next[static_cast<size_t>(c)] < members[static_cast<size_t>(c)].size()) {
          add_member(c);
          any = true;
        }
      }
    }
  }

  // Runs of chosen frames per piece; a run shorter than two patches grows inside its piece.
  for (size_t q = 0; q < pieces.size(); ++q) {
    const Piece& piece = pieces[q];
    for (int f = piece.first; f < piece.end;) {
      if (!chosen[static_cast<size_t>(f)]) {
        ++f;
        continue;
      }
      int g = f;
      while (g < piece.end && chosen[static_cast<size_t>(g)]) ++g;
      if (g - f < p + 1) {
        const int grow_end = std::min(piece.end, f + p + 1);
        const int lo = std::max(piece.first, grow_end - (p + 1));
        mark(static_cast<int>(q), lo, grow_end - 1);
        g = std::max(g, grow_end);
        while (g < piece.end && chosen[static_cast<size_t>(g)]) ++g;
        f = std::min(f, lo);
      }
      out.segments.push_back({f, g - f});
      f = g;
    }
  }
  // A run grown backwards may have reached the run before it in the piece: merge touching runs.
  std::vector<Segment> merged;
  for (const Segment& s : out.segments) {
    if (!merged.empty() && merged.back().first + merged.back().frames >= s.first &&
        piece_of(merged.back().first) == piece_of(s.first)) {
      merged.back().frames =
          std::max(merged.back().first + merged.back().frames, s.first + s.frames) -
          merged.back().first;
    } else {
      merged.push_back(s);
    }
  }
  out.segments = std::move(merged);
  out.frames = 0;
  for (const Segment& s : out.segments) out.frames += s.frames;
  out.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

}  // namespace mamm::align
