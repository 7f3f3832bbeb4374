// Types shared by the cascade controllers (outer position loop, inner attitude loop).
#pragma once

#include "quadsmc/core/quadrotor_plant.h"
#include "quadsmc/core/so3.h"
#include "quadsmc/core/trajectory.h"

namespace quadsmc {

/// What a controller believes about the vehicle (it keeps this nominal model
/// when the true mass or inertia steps during a run).
struct NominalModel {
  double mass_kg{2.0};
  Mat3d inertia_B_kgm2{Mat3d::Identity()};
  Vec3d drag_Ns_per_m{Vec3d::Zero()};
  double gravity_mps2{9.81};
};

/// Output of a position loop: the desired force vector and attitude.
struct OuterLoopOutput {
  Vec3d force_W_N{Vec3d::Zero()};  ///< F_d = m A in W; thrust T = F_d . R_WB e3
  AttitudeReference attitude;      ///< R_WD and feedforward rates expressed in D
  /// SMC only: the outer sliding variable s = c e_p + e_v (eq. 7), expressed in W [m/s]. Zero for
  /// laws without a sliding surface (PD, PID): their position error is the log's e_p.
  Vec3d smc_s_W_mps{Vec3d::Zero()};
};

/// Output of an attitude loop.
struct InnerLoopOutput {
  Vec3d moment_B_Nm{Vec3d::Zero()};
  Vec3d e_R{Vec3d::Zero()};  ///< attitude error vector [-]
  Vec3d e_w{Vec3d::Zero()};  ///< angular velocity error [rad/s]
  /// SMC only: the inner sliding variable s = beta e_R + e_w (eq. 21), expressed in B [rad/s]. Zero
  /// for laws without a sliding surface (PD, PID): their rate error is e_w.
  Vec3d smc_s_B_radps{Vec3d::Zero()};
};

/// Thrust along the current body z for a desired force: T = F_d . R_WB e3 (eq. 10).
inline double ThrustAlongBodyZ(const Vec3d& force_W_N, const Mat3d& R_WB) { return force_W_N.dot(R_WB.col(2)); }

/// Expresses feedforward rates (given in the feedforward frame F) in the
/// actual desired frame D: w_D = R_WD^T R_WF w_F.
AttitudeReference ReexpressRates(const AttitudeReference& feedforward, const Mat3d& R_WD);

}  // namespace quadsmc
