#include <cmath>
#include <limits>
#include <mamm/ot/fsugw_objective.hpp>
#include <mamm/ot/gw_gradient.hpp>
#include <mamm/ot/gw_loss.hpp>

namespace mamm::ot {

template <typename Scalar>
FsugwTerms fsugw_objective(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& C,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& b,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T,
                           const FsugwOptions& options,
                           Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>* gradient) {
  const bool balanced = std::isinf(options.lambda);
  const bool has_c = C.size() > 0;
  const double kappa = options.scale_by_rows ? static_cast<double>(T.rows()) : 1.0;
  FsugwTerms terms;
  terms.gw = gw_loss<Scalar>(D_Y, D_X, T);
  terms.w = has_c ? (C.template cast<double>().cwiseProduct(T.template cast<double>())).sum() : 0.0;
  const Eigen::VectorXd nu = T.template cast<double>().colwise().sum().transpose();
  for (Eigen::Index k = 0; k < nu.size(); ++k) {
    const double bk = static_cast<double>(b(k));
    terms.kl += (nu(k) > 0 ? nu(k) * std::log(nu(k) / bk) : 0.0) - nu(k) + bk;
  }
  for (Eigen::Index k = 0; k < T.cols(); ++k) {
    for (Eigen::Index i = 0; i < T.rows(); ++i) {
      const double t = static_cast<double>(T(i, k));
      if (t > 0) terms.entropy -= t * (std::log(t) - 1.0);
    }
  }
  const double smooth = options.alpha * terms.gw + (1.0 - options.alpha) * terms.w +
                        (balanced ? 0.0 : options.lambda * terms.kl);
  terms.objective = kappa * smooth - options.epsilon * terms.entropy;

  if (gradient != nullptr) {
    using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
    const auto s_alpha = static_cast<Scalar>(options.alpha);
    const auto s_kappa = static_cast<Scalar>(kappa);
    Matrix g = s_alpha * gw_gradient<Scalar>(D_Y, D_X, T);
    if (has_c) g += (Scalar(1) - s_alpha) * C;
    if (!balanced) {
      const auto s_lambda = static_cast<Scalar>(options.lambda);
      for (Eigen::Index k = 0; k < T.cols(); ++k) {
        g.col(k).array() +=
            s_lambda * static_cast<Scalar>(std::log(nu(k) / static_cast<double>(b(k))));
      }
    }
    g *= s_kappa;
    g.array() += static_cast<Scalar>(options.epsilon) * T.array().log();
    *gradient = std::move(g);
  }
  return terms;
}

template FsugwTerms fsugw_objective<float>(const Eigen::MatrixXf&, const Eigen::MatrixXf&,
                                           const Eigen::MatrixXf&, const Eigen::VectorXf&,
                                           const Eigen::MatrixXf&, const FsugwOptions&,
                                           Eigen::MatrixXf*);
template FsugwTerms fsugw_objective<double>(const Eigen::MatrixXd&, const Eigen::MatrixXd&,
                                            const Eigen::MatrixXd&, const Eigen::VectorXd&,
                                            const Eigen::MatrixXd&, const FsugwOptions&,
                                            Eigen::MatrixXd*);

}  // namespace mamm::ot
