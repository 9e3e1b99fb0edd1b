#include "mamm/align/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "mamm/patch/patches.hpp"
#include "parallel/workers.hpp"

namespace mamm::align {
namespace {

std::vector<double> upper_triangle(const Eigen::MatrixXd& D) {
  std::vector<double> v;
  v.reserve(static_cast<size_t>(D.rows() * (D.rows() - 1) / 2));
  for (Eigen::Index j = 1; j < D.cols(); ++j) {
    for (Eigen::Index i = 0; i < j; ++i) v.push_back(D(i, j));
  }
  return v;
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const size_t n = std::min(a.size(), b.size());
  if (n < 2) return 0.0;
  double ma = 0, mb = 0;
  for (size_t i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= static_cast<double>(n);
  mb /= static_cast<double>(n);
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

Eigen::VectorXd speeds(const Eigen::MatrixXd& X) {
  if (X.rows() < 2) return Eigen::VectorXd();
  return (X.bottomRows(X.rows() - 1) - X.topRows(X.rows() - 1)).rowwise().norm();
}

double mean_second_difference(const Eigen::MatrixXd& X) {
  if (X.rows() < 3) return 0.0;
  const Eigen::MatrixXd d2 =
      X.bottomRows(X.rows() - 2) - 2.0 * X.middleRows(1, X.rows() - 2) + X.topRows(X.rows() - 2);
  return d2.rowwise().squaredNorm().mean();
}

// Fixed row chunks of the Gram products below (the same bits for any thread count).
constexpr Eigen::Index kGramRows = 128;

// M = A B^T (#rows(A) square; A and B have the same shape) where M is symmetric in exact
// arithmetic: only the lower triangle is formed, by fixed chunks of kGramRows rows on up to
// `threads` threads, then mirrored, so M is exactly symmetric.
Eigen::MatrixXd symmetric_product(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, int threads) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXd M(n, n);
  const int chunks = static_cast<int>((n + kGramRows - 1) / kGramRows);
  auto chunk = [&](int c) {
    const Eigen::Index r0 = c * kGramRows, h = std::min<Eigen::Index>(kGramRows, n - r0);
    M.block(r0, 0, h, r0 + h).noalias() = A.middleRows(r0, h) * B.topRows(r0 + h).transpose();
  };
  parallel::for_chunks(chunks, threads, chunk);
  for (Eigen::Index j = 1; j < n; ++j) M.col(j).head(j) = M.row(j).head(j).transpose();
  return M;
}

// A K^T by fixed chunks of kGramRows rows of A (the same bits for any thread count).
Eigen::MatrixXd product_transposed(const Eigen::MatrixXd& A, const Eigen::MatrixXd& K,
                                   int threads) {
  Eigen::MatrixXd M(A.rows(), K.rows());
  const int chunks = static_cast<int>((A.rows() + kGramRows - 1) / kGramRows);
  auto chunk = [&](int c) {
    const Eigen::Index r0 = c * kGramRows, h = std::min<Eigen::Index>(kGramRows, A.rows() - r0);
    M.middleRows(r0, h).noalias() = A.middleRows(r0, h) * K.transpose();
  };
  parallel::for_chunks(chunks, threads, chunk);
  return M;
}

// Squared distances between rows from their Gram entries: d2(i, k) = a_i + b_k - 2 g(i, k),
// clamped at 0 (rounding), as patch::squared_frame_distances forms them.
Eigen::MatrixXd squared_from_gram(const Eigen::MatrixXd& g, const Eigen::VectorXd& a,
                                  const Eigen::VectorXd& b) {
  Eigen::MatrixXd d(g.rows(), g.cols());
  for (Eigen::Index k = 0; k < g.cols(); ++k)
    d.col(k) = ((-2.0 * g.col(k) + a).array() + b[k]).cwiseMax(0.0).matrix();
  return d;
}

// The distances from patches of `spec` to themselves made exactly symmetric with a zero diagonal,
// as patch::self_distances returns them.
Eigen::MatrixXd symmetrised(Eigen::MatrixXd d) {
  d = 0.5 * (d + d.transpose()).eval();
  d.diagonal().setZero();
  return d;
}

}  // namespace

QualityReference quality_reference(const Eigen::MatrixXd& X, int p, int threads) {
  QualityReference r;
  r.X = X;
  r.patch = p;
  const patch::PatchSpec spec{p, false};
  Eigen::MatrixXd self;
  if (quality_through_weights(X)) {
    // The Gram matrix of the centred frames, and X's own patch distances from it.
    const Eigen::MatrixXd centred = X.rowwise() - X.colwise().mean();
    r.gram = symmetric_product(centred, centred, threads);
    const Eigen::VectorXd norms = r.gram.diagonal();
    self = symmetrised(patch::distances_from_squared(squared_from_gram(r.gram, norms, norms), spec,
                                                     spec, threads));
  } else {
    self = patch::self_distances(X, spec, threads);
  }
  const std::vector<double> ux = upper_triangle(self);
  r.mean_distance = mean(ux);
  std::vector<double> sorted = ux;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                   sorted.end());
  r.median_distance = sorted.empty() ? 0.0 : sorted[sorted.size() / 2];
  const Eigen::VectorXd so = speeds(X);
  if (so.size() > 0) {
    std::vector<double> v(so.data(), so.data() + so.size());
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    r.still_threshold = 0.1 * v[v.size() / 2];
    r.still_fraction = (so.array() < r.still_threshold).cast<double>().mean();
  }
  r.jitter = mean_second_difference(X);
  return r;
}

Quality quality(const QualityReference& ref, const Eigen::MatrixXd& Xp, const Eigen::MatrixXd& Y,
                bool loop, int threads, const Eigen::MatrixXd* weights) {
  Quality q;
  const patch::PatchSpec sx{ref.patch, false};
  const patch::PatchSpec sy{ref.patch, loop};
  // Through the Gram matrix when the output is a known blend of X (Xp = F X, rows of F summing to
  // 1, so Xp - mean = F Xc): Xp's Gram is F G F^T, its cross Gram with X is F G. Shapes:
  // F #frames_y x #frames_x, G #frames_x square.
  const bool by_gram = weights != nullptr && ref.gram.size() > 0 && weights->rows() == Xp.rows() &&
                       weights->cols() == ref.gram.rows() &&
                       ((weights->rowwise().sum().array() - 1.0).abs() <= 1e-9).all();
  Eigen::MatrixXd self_xp, cross;
  if (by_gram) {
    const Eigen::MatrixXd K = product_transposed(*weights, ref.gram, threads);  // F G (G = G^T)
    const Eigen::MatrixXd H = symmetric_product(K, *weights, threads);          // F G F^T
    const Eigen::VectorXd hn = H.diagonal();
    const Eigen::VectorXd gn = ref.gram.diagonal();
    self_xp =
        symmetrised(patch::distances_from_squared(squared_from_gram(H, hn, hn), sy, sy, threads));
    cross = patch::distances_from_squared(squared_from_gram(K, hn, gn), sy, sx, threads);
  } else {
    self_xp = patch::self_distances(Xp, sy, threads);
    cross = patch::distances(Xp, sy, ref.X, sx, false, threads);
  }
  const std::vector<double> uxp = upper_triangle(self_xp);
  const std::vector<double> uy = upper_triangle(patch::self_distances(Y, sy, threads));
  q.structure = pearson(uxp, uy);
  q.spread = ref.mean_distance > 0 ? mean(uxp) / ref.mean_distance : 0.0;
  q.fidelity =
      ref.median_distance > 0 ? cross.rowwise().minCoeff().mean() / ref.median_distance : 0.0;
  const Eigen::VectorXd sp = speeds(Xp);
  if (ref.X.rows() >= 2 && sp.size() > 0) {
    q.static_frames = (sp.array() < ref.still_threshold).cast<double>().mean() - ref.still_fraction;
  }
  q.jitter = ref.jitter > 0 ? mean_second_difference(Xp) / ref.jitter : 0.0;
  return q;
}

Quality quality(const Eigen::MatrixXd& X, const Eigen::MatrixXd& Xp, const Eigen::MatrixXd& Y,
                int p, bool loop, int threads) {
  return quality(quality_reference(X, p, threads), Xp, Y, loop, threads);
}

double dominant_period(const Eigen::MatrixXd& X) {
  const Eigen::Index n = X.rows();
  if (n < 4) return 0.0;
  const Eigen::MatrixXd Z = X.rowwise() - X.colwise().mean();
  const Eigen::Index max_lag = n / 2;
  Eigen::VectorXd ac(max_lag + 1);
  for (Eigen::Index lag = 0; lag <= max_lag; ++lag) {
    ac[lag] = (Z.topRows(n - lag).array() * Z.bottomRows(n - lag).array()).sum() /
              static_cast<double>(n - lag);
  }
  std::vector<Eigen::Index> peaks;
  for (Eigen::Index l = 1; l < max_lag; ++l) {
    if (ac[l] > ac[l - 1] && ac[l] >= ac[l + 1] && ac[l] > 0) peaks.push_back(l);
  }
  if (peaks.empty()) return 0.0;
  double best = 0;
  for (Eigen::Index l : peaks) best = std::max(best, ac[l]);
  for (Eigen::Index l : peaks) {
    if (ac[l] >= 0.7 * best) {
      // Parabolic refinement of the peak position.
      const double y0 = ac[l - 1], y1 = ac[l], y2 = ac[l + 1];
      const double den = y0 - 2 * y1 + y2;
      return static_cast<double>(l) + (den != 0 ? 0.5 * (y0 - y2) / den : 0.0);
    }
  }
  return 0.0;
}

Eigen::VectorXi nearest_rows(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  const Eigen::MatrixXd d = patch::squared_frame_distances(A, B);
  Eigen::VectorXi out(A.rows());
  for (Eigen::Index i = 0; i < A.rows(); ++i) d.row(i).minCoeff(&out[i]);
  return out;
}

}  // namespace mamm::align
