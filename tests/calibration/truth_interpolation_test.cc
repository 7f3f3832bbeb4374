#include "quadsmc/calibration/truth_interpolation.h"

#include <gtest/gtest.h>

#include "quadsmc/core/so3.h"

namespace quadsmc::calibration {
namespace {

// Tolerance: double rounding of a handful of operations on O(1) numbers.
constexpr double kTol = 1e-12;

std::vector<io::TruthPose> ConstantRateTurn() {
  // Rotation about a fixed axis at a constant rate, straight-line position:
  // exactly what linear + SLERP interpolation reproduce.
  std::vector<io::TruthPose> tr;
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  for (int i = 0; i <= 10; ++i) {
    const double t = 0.01 * i;
    tr.push_back(
        {t, Eigen::Vector3d(1.0 + 2.0 * t, -t, 0.5), Eigen::Quaterniond(ExpSO3(Eigen::Vector3d(4.0 * t * axis)))});
  }
  return tr;
}

TEST(TruthInterpolation, ReproducesLinearMotionAndConstantRateRotation) {
  const auto tr = ConstantRateTurn();
  const TruthInterpolator interp(tr, 0.05);
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  for (double t : {0.0, 0.0037, 0.015, 0.0999, 0.1}) {
    const auto p = interp.At(t);
    ASSERT_TRUE(p.has_value()) << t;
    EXPECT_LT((p->p_WB - Eigen::Vector3d(1.0 + 2.0 * t, -t, 0.5)).norm(), kTol) << t;
    EXPECT_LT((p->R_WB - ExpSO3(Eigen::Vector3d(4.0 * t * axis))).norm(), 1e-9) << t;
    EXPECT_TRUE(IsRotation(p->R_WB));
  }
}

TEST(TruthInterpolation, RefusesOutsideAndAcrossGaps) {
  auto tr = ConstantRateTurn();
  tr.erase(tr.begin() + 3, tr.begin() + 9);  // leaves a 70 ms gap between 0.02 and 0.09
  const TruthInterpolator interp(tr, 0.05);
  EXPECT_FALSE(interp.At(-0.001).has_value());
  EXPECT_FALSE(interp.At(0.1001).has_value());
  EXPECT_FALSE(interp.At(0.05).has_value());
  EXPECT_TRUE(interp.At(0.02).has_value());  // on a sample next to the gap
  EXPECT_TRUE(interp.At(0.09).has_value());
  EXPECT_TRUE(interp.At(0.095).has_value());
}

TEST(TruthInterpolation, SlerpTakesTheShortArcForSignFlippedQuaternions) {
  std::vector<io::TruthPose> tr(2);
  tr[0].t_s = 0.0;
  tr[1].t_s = 0.01;
  tr[0].q_WB = Eigen::Quaterniond(RotZ(0.1));
  tr[1].q_WB = Eigen::Quaterniond(RotZ(0.2));
  tr[1].q_WB.coeffs() *= -1.0;  // same rotation, opposite hemisphere
  const auto p = TruthInterpolator(tr, 0.05).At(0.005);
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(RotationAngle(RotZ(0.15).transpose() * p->R_WB), 0.0, 1e-9);
}

}  // namespace
}  // namespace quadsmc::calibration
