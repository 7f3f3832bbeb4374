// The true state a sensor model samples from.
#pragma once

#include <Eigen/Core>

#include "quadsmc/core/so3.h"

namespace quadsmc::estimation {

/// Kinematics of the body B in the world W at one instant (quadsmc/core/NOTATION.md).
/// A simulator fills it from its state and state derivative.
struct TrueKinematics {
  Vec3d p_WB{Vec3d::Zero()};    ///< position of B's origin in W [m]
  Vec3d v_WB_W{Vec3d::Zero()};  ///< velocity of B in W, expressed in W [m/s]
  Mat3d R_WB{Mat3d::Identity()};  ///< attitude, maps B coordinates to W
  Vec3d w_WB_B{Vec3d::Zero()};  ///< angular velocity of B in W, expressed in B [rad/s]
  Vec3d a_WB_W{Vec3d::Zero()};  ///< acceleration of B in W, expressed in W [m/s^2]
};

}  // namespace quadsmc::estimation
