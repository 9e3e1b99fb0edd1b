#include <mamm/ot/gw_gradient.hpp>

namespace mamm::ot {

template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> gw_gradient(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& mu,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& nu) {
  using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  const Vector row_term = D_Y.cwiseAbs2() * mu;  // (D_Y .* D_Y) mu
  const Vector col_term = D_X.cwiseAbs2() * nu;  // (D_X .* D_X) nu
  Matrix DYT;
  DYT.noalias() = D_Y * T;  // GEMM 1: L_Y^2 L_X
  Matrix grad;
  grad.noalias() = DYT * D_X;  // GEMM 2: L_Y L_X^2
  grad.array() *= Scalar(-4);
  grad.colwise() += Scalar(2) * row_term;
  grad.rowwise() += Scalar(2) * col_term.transpose();
  return grad;
}

template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> gw_gradient(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T) {
  const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> mu = T.rowwise().sum();
  const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> nu = T.colwise().sum().transpose();
  return gw_gradient<Scalar>(D_Y, D_X, T, mu, nu);
}

#define MAMM_OT_INSTANTIATE(S)                                                                 \
  template Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> gw_gradient<S>(                    \
      const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>&,                                 \
      const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>&,                                 \
      const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>&,                                 \
      const Eigen::Matrix<S, Eigen::Dynamic, 1>&, const Eigen::Matrix<S, Eigen::Dynamic, 1>&); \
  template Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> gw_gradient<S>(                    \
      const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>&,                                 \
      const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>&,                                 \
      const Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>&);
MAMM_OT_INSTANTIATE(float)
MAMM_OT_INSTANTIATE(double)
#undef MAMM_OT_INSTANTIATE

}  // namespace mamm::ot
