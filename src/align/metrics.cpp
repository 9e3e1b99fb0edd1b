#include "mamm/align/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "mamm/patch/patches.hpp"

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

}  // namespace

QualityReference quality_reference(const Eigen::MatrixXd& X, int p, int threads) {
  QualityReference r;
  r.X = X;
  r.patch = p;
  const std::vector<double> ux =
      upper_triangle(patch::self_distances(X, patch::PatchSpec{p, false}, threads));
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
                bool loop, int threads) {
  Quality q;
  const patch::PatchSpec sx{ref.patch, false};
  const patch::PatchSpec sy{ref.patch, loop};
  const std::vector<double> uxp = upper_triangle(patch::self_distances(Xp, sy, threads));
  const std::vector<double> uy = upper_triangle(patch::self_distances(Y, sy, threads));
  q.structure = pearson(uxp, uy);
  q.spread = ref.mean_distance > 0 ? mean(uxp) / ref.mean_distance : 0.0;
  const Eigen::MatrixXd cross = patch::distances(Xp, sy, ref.X, sx, false, threads);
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
