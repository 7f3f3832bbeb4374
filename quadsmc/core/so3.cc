#include "quadsmc/core/so3.h"

#include <Eigen/SVD>

namespace quadsmc {

Vec3d LogSO3(const Mat3d& R) {
  const double cos_theta = std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0);
  const Vec3d v = VeeOfAntisymmetrised(R) * 0.5;  // = sin(theta) n
  const double sin_theta = v.norm();
  const double theta = std::atan2(sin_theta, cos_theta);
  if (theta < 1e-4) {
    // theta / sin(theta) = 1 + theta^2/6 + O(theta^4); the O(theta^4) term is < 1e-17.
    return (1.0 + theta * theta / 6.0) * v;
  }
  if (theta < M_PI - 1e-3) {
    return (theta / sin_theta) * v;
  }
  // Near pi: R + R^T = 2 cos(theta) I + 2 (1 - cos(theta)) n n^T. Take the
  // column of n n^T with the largest diagonal for conditioning, then fix the
  // sign of n from v = sin(theta) n (which still carries it for theta < pi).
  const Mat3d S = (R + R.transpose() - 2.0 * cos_theta * Mat3d::Identity()) / (2.0 * (1.0 - cos_theta));
  int i = 0;
  S.diagonal().maxCoeff(&i);
  Vec3d n = S.col(i) / std::sqrt(std::max(S(i, i), 1e-300));
  n.normalize();
  if (n.dot(v) < 0.0) n = -n;
  return theta * n;
}

bool IsRotation(const Mat3d& R, double tol) {
  if (!R.allFinite()) return false;
  return (R.transpose() * R - Mat3d::Identity()).norm() <= tol && std::abs(R.determinant() - 1.0) <= tol;
}

Mat3d ProjectToSO3(const Mat3d& M) {
  Eigen::JacobiSVD<Mat3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3d D = Mat3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace quadsmc
