#include <mamm/ot/gw_loss.hpp>

namespace mamm::ot {

template <typename Scalar>
double gw_loss(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_Y,
               const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& D_X,
               const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& T) {
  const Eigen::MatrixXd Td = T.template cast<double>();
  const Eigen::VectorXd mu = Td.rowwise().sum();
  const Eigen::VectorXd nu = Td.colwise().sum().transpose();
  const Eigen::MatrixXd DY = D_Y.template cast<double>();
  const Eigen::MatrixXd DX = D_X.template cast<double>();
  const Eigen::MatrixXd DYT = DY * Td;
  const double cross = (DYT * DX).cwiseProduct(Td).sum();
  return mu.dot(DY.cwiseAbs2() * mu) + nu.dot(DX.cwiseAbs2() * nu) - 2.0 * cross;
}

template double gw_loss<float>(const Eigen::MatrixXf&, const Eigen::MatrixXf&,
                               const Eigen::MatrixXf&);
template double gw_loss<double>(const Eigen::MatrixXd&, const Eigen::MatrixXd&,
                                const Eigen::MatrixXd&);

}  // namespace mamm::ot
