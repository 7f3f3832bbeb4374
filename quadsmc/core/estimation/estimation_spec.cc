#include "quadsmc/core/estimation/estimation_spec.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <set>

namespace quadsmc {

std::vector<estimation::UwbAnchor> RectangleAnchors(const AnchorRectangle& r) {
  const Vec3d o(r.origin_x_m, r.origin_y_m, r.z0_m);
  // eq. (37) order: A0 = (0, 0), A1 = (0, Y0), A2 = (X0, Y0), A3 = (X0, 0).
  return {{0, o, r.range_bias_m},
          {1, o + Vec3d(0.0, r.y0_m, 0.0), r.range_bias_m},
          {2, o + Vec3d(r.x0_m, r.y0_m, 0.0), r.range_bias_m},
          {3, o + Vec3d(r.x0_m, 0.0, 0.0), r.range_bias_m}};
}

double ChiSquareGate(int dof, double probability) {
  if (probability >= 1.0) return std::numeric_limits<double>::infinity();
  // CDFs: dof 1: erf(sqrt(x/2)); dof 3: erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2).
  const auto cdf = [dof](double x) {
    const double e = std::erf(std::sqrt(0.5 * x));
    return dof == 1 ? e : e - std::sqrt(2.0 * x / std::numbers::pi) * std::exp(-0.5 * x);
  };
  double lo = 0.0;
  double hi = 200.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::string ValidateEstimation(const EstimationSpec& e) {
  const int n = static_cast<int>(e.anchors.size());
  if (n < 4 || n > estimation::kMaxAnchors) {
    return "estimation.sensors.uwb.anchors: need 4 to " + std::to_string(estimation::kMaxAnchors) + " anchors";
  }
  std::set<int> ids;
  for (const auto& a : e.anchors) {
    if (!ids.insert(a.id).second) return "estimation.sensors.uwb.anchors: duplicate anchor id " + std::to_string(a.id);
    if (!a.p_WA.allFinite() || !std::isfinite(a.range_bias_m)) return "estimation.sensors.uwb.anchors: not finite";
  }
  if (!(e.imu.rate_hz > 0.0)) return "estimation.sensors.imu.rate_hz: must be > 0";
  for (const auto* axis : {&e.imu.gyro, &e.imu.accel}) {
    const char* name = axis == &e.imu.gyro ? "gyro" : "accel";
    if (!(axis->full_scale > 0.0) || axis->lsb < 0.0 || axis->noise_density < 0.0 || axis->bias_random_walk < 0.0 ||
        axis->initial_bias_sigma < 0.0) {
      return std::string("estimation.sensors.imu.") + name + ": full_scale must be > 0 and the other fields >= 0";
    }
  }
  const auto& u = e.uwb;
  if (!(u.rate_hz > 0.0)) return "estimation.sensors.uwb.rate_hz: must be > 0";
  if (!(u.noise_variance_m2 >= 0.0)) return "estimation.sensors.uwb.noise_variance_m2: must be >= 0";
  if (!(u.dropout_probability >= 0.0 && u.dropout_probability <= 1.0)) {
    return "estimation.sensors.uwb.dropout_probability: must be in [0, 1]";
  }
  if (!(u.nlos_probability >= 0.0 && u.nlos_probability <= 1.0)) {
    return "estimation.sensors.uwb.nlos_probability: must be in [0, 1]";
  }
  if (!(u.nlos_shape > 0.0) || !(u.nlos_scale_m >= 0.0))
    return "estimation.sensors.uwb: nlos_shape > 0, nlos_scale_m >= 0";
  if (!(e.multilateration_range_sigma_m > 0.0)) return "estimation.multilateration_range_sigma_m: must be > 0";
  if (!(e.gate_probability > 0.5 && e.gate_probability <= 1.0)) return "estimation.gate_probability: must be in (0.5, 1]";
  if (!(e.log_anchor_prior_sigma_m >= 0.0)) return "estimation.flight_log.anchor_prior_sigma_m: must be >= 0";
  if (!(e.range_kf.process_variance_m2 >= 0.0) || !(e.range_kf.measurement_variance_m2 > 0.0)) {
    return "estimation.range_kf: process_variance_m2 >= 0, measurement_variance_m2 > 0";
  }
  const auto& c = e.complementary;
  if (c.k_p < 0.0 || c.k_i < 0.0 || c.k_mag < 0.0 || c.k_acc < 0.0) return "estimation.complementary: gains must be >= 0";
  return "";
}

}  // namespace quadsmc
