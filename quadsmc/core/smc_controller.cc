#include "quadsmc/core/smc_controller.h"

#include "quadsmc/core/desired_attitude.h"

namespace quadsmc {
SmcController::SmcController(const SmcGains& gains, const NominalModel& model) : gains_(gains), model_(model) {}

OuterLoopOutput SmcController::ComputeOuter(const RigidBodyState& x, const FlatReference& ref, bool with_rates) const {
  const SmcOuterGains& g = gains_.outer;
  const double m = model_.mass_kg;
  const Vec3d K_over_m = model_.drag_Ns_per_m / m;
  const Vec3d e_p = ref.p_WD - x.p_WB;          // eq. (6)
  const Vec3d e_v = ref.v_WD_W - x.v_WB_W;      // eq. (6)
  const Vec3d s = g.c.cwiseProduct(e_p) + e_v;  // eq. (7)
  Vec3d A = g.c.cwiseProduct(e_v) + g.k.cwiseProduct(s) + g.eta.cwiseProduct(Sat(s.cwiseQuotient(g.phi))) + ref.a_WD_W +
            K_over_m.cwiseProduct(x.v_WB_W);
  A.z() += model_.gravity_mps2;

  OuterLoopOutput out;
  // Bounded before the attitude is formed, so that R_WD, the thrust and the
  // feedforward rates all describe the command the vehicle is given.
  A = BoundThrustVector(A, g.thrust_bound, m);
  out.force_W_N = m * A;
  out.smc_s_W_mps = s;
  const Mat3d R_WD = DesiredRotation(A, ref.yaw_rad, x.R_WB.col(2));
  out.attitude = with_rates
                     ? ReexpressRates(FeedforwardAttitude(ref, model_.gravity_mps2, K_over_m, g.thrust_bound, m), R_WD)
                     : AttitudeReference{R_WD, Vec3d::Zero(), Vec3d::Zero()};
  return out;
}

Vec3d AttitudeErrorRate(const Mat3d& R_e, const Vec3d& e_w, double epsilon) {
  return smc_detail::ErrorRate(R_e, e_w, epsilon);
}

}  // namespace quadsmc
