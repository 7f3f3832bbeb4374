// Shared helpers of the estimation tests: chi-square intervals and a truth
// trajectory that is exactly the EKF's discrete motion model.
#pragma once

#include <cmath>

#include <boost/math/distributions/chi_squared.hpp>

#include "quadsmc/core/estimation/random.h"
#include "quadsmc/core/estimation/true_kinematics.h"
#include "quadsmc/core/so3.h"
#include "tests/common/random_states.h"

namespace quadsmc::estimation::testing {

/// Two-sided interval of a chi-square variable with dof degrees of freedom
/// holding probability 1 - alpha.
struct Interval {
  double lo;
  double hi;
};
inline Interval ChiSquareInterval(double dof, double alpha) {
  const boost::math::chi_squared dist(dof);
  return {boost::math::quantile(dist, 0.5 * alpha), boost::math::quantile(dist, 1.0 - 0.5 * alpha)};
}

// The estimation tests pass their generator by pointer; the draws are those of tests/common/random_states.h.
inline Vec3d RandomNormal3(Rng* rng) { return test::NormalVec3(*rng); }
inline Vec3d RandomUniform3(Rng* rng, double lo, double hi) { return test::UniformVec3(*rng, lo, hi); }
inline Mat3d RandomRotation(Rng* rng, double max_angle) { return test::RandomRotation(*rng, max_angle); }

/// A flying body whose body rate and world acceleration are piecewise
/// constant over each step dt and that moves by exactly the discrete model
/// of eq. (46) (with exact attitude integration). The acceleration tracks a
/// 1 m circle at 0.5 rad/s with a height wave through a stiff PD, so the
/// trajectory stays bounded while the attitude wanders on its own.
class DiscreteTruth {
 public:
  DiscreteTruth() {
    x_.p_WB = Vec3d(1.0, 0.0, 1.0);
    x_.v_WB_W = Vec3d(0.0, 0.5, 0.2);
    x_.R_WB = Mat3d::Identity();
    Refresh();
  }

  const TrueKinematics& kinematics() const { return x_; }
  double t() const { return t_; }

  void Step(double dt) {
    const Vec3d a = x_.a_WB_W;
    x_.p_WB += x_.v_WB_W * dt + 0.5 * dt * dt * a;
    x_.v_WB_W += a * dt;
    x_.R_WB = x_.R_WB * ExpSO3(Vec3d(x_.w_WB_B * dt));
    t_ += dt;
    Refresh();
  }

 private:
  void Refresh() {
    const double t = t_;
    const Vec3d p_ref(std::cos(0.5 * t), std::sin(0.5 * t), 1.0 + 0.2 * std::sin(t));
    const Vec3d v_ref(-0.5 * std::sin(0.5 * t), 0.5 * std::cos(0.5 * t), 0.2 * std::cos(t));
    const Vec3d a_ref(-0.25 * std::cos(0.5 * t), -0.25 * std::sin(0.5 * t), -0.2 * std::sin(t));
    x_.a_WB_W = a_ref + 4.0 * (p_ref - x_.p_WB) + 4.0 * (v_ref - x_.v_WB_W);
    x_.w_WB_B = Vec3d(0.4 * std::sin(1.1 * t), 0.3 * std::cos(0.7 * t), 0.5 * std::sin(0.3 * t));
  }

  double t_{0.0};
  TrueKinematics x_;
};

}  // namespace quadsmc::estimation::testing
