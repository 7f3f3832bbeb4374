// What a scenario says about the state the controller sees:
// the true plant state, or the output of simulated sensors and the
// Section 5 estimators of Xia et al. 2017. Plain data; parsed by io/, run by
// EstimatedStateController (quadsmc/core/estimation/estimated_state_controller.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/core/estimation/complementary_filter.h"
#include "quadsmc/core/estimation/ekf.h"
#include "quadsmc/core/estimation/imu_model.h"
#include "quadsmc/core/estimation/range_kf.h"
#include "quadsmc/core/estimation/uwb_model.h"

namespace quadsmc {

enum class StateSource {
  kTrue,       ///< the controller reads the plant state (Section 4 simulations)
  kEstimated,  ///< the controller reads the estimator (Section 5 experiments)
};

enum class EstimatorKind {
  /// The paper's chain: range KF (eq. 38) -> multilateration (eqs. 37, 39) ->
  /// EKF position update (eq. 47) at the UWB rate.
  kEkfPosition,
  /// Tightly coupled: the EKF fuses each raw range (no range KF, no trilateration).
  kEkfRanges,
};

enum class AttitudeSource {
  kComplementary,  ///< Mahony filter at the IMU rate (the paper: "acquired by a complementary filter")
  kEkf,            ///< the EKF's own attitude
};

/// The paper's rectangle (eq. 37, Figure 10): A0 = o, A1 = o + (0, Y0), A2 =
/// o + (X0, Y0), A3 = o + (X0, 0), all at height Z0. The default centres a
/// 6 m x 6 m rectangle on the Section 4 helix (centre at the origin) with the
/// anchors on the floor (Z0 = 0): the tag stays on one side of the anchor
/// plane for the whole helix (z from 0 to 5 m), so eq. (39)'s sign is known.
struct AnchorRectangle {
  double x0_m{6.0};
  double y0_m{6.0};
  double z0_m{0.0};
  double origin_x_m{-3.0};
  double origin_y_m{-3.0};
  double range_bias_m{0.0};  ///< same bias for every anchor [m]
};
std::vector<estimation::UwbAnchor> RectangleAnchors(const AnchorRectangle& r);

/// Simulated magnetometer (the paper's LSM303D): m_B = R_WB^T m_W + noise, unit field.
struct MagnetometerSpec {
  bool enabled{true};
  Vec3d m_W{Vec3d::UnitX()};  ///< field direction in W (normalised on use)
  double noise_sigma{0.005};  ///< per-sample white noise on the unit field [-]
};

struct EstimationSpec {
  estimation::ImuSpec imu;
  /// The anchors the UWB model ranges to; the estimator knows them exactly
  /// (positions and range biases: a calibrated installation).
  std::vector<estimation::UwbAnchor> anchors{RectangleAnchors(AnchorRectangle{})};
  estimation::UwbSpec uwb;
  MagnetometerSpec magnetometer;
  EstimatorKind estimator{EstimatorKind::kEkfPosition};
  AttitudeSource attitude{AttitudeSource::kComplementary};
  estimation::RangeKfParams range_kf;  ///< the paper's q = 1e-4, r = 0.018
  /// 1-sigma range noise the multilateration assumes [m]; its covariance
  /// sigma^2 (J^T J)^-1 is the R of the EKF position update.
  double multilateration_range_sigma_m{0.1341640786499874};  // sqrt(0.018)
  /// k_mag = 1: the paper's filter uses the magnetometer (Section 5.1).
  estimation::ComplementaryFilterParams complementary{.k_mag = 1.0};
  /// The EKF starts at the true initial state (a surveyed, level take-off
  /// spot) with these sigmas and zero bias estimates.
  estimation::EkfInitialSigmas initial_sigmas{
      .p_m = 0.05, .v_mps = 0.05, .theta_rad = 0.01, .b_a_mps2 = 0.1, .b_g_radps = 0.02};
  /// Chi-square gate on the EKF updates, as a probability of a good update
  /// passing (0.999); 1 disables the gate.
  double gate_probability{0.999};
  /// The IMU's turn-on biases are drawn from the spec's initial_bias_sigma (true) or zero.
  bool random_turn_on_bias{true};
  std::uint64_t seed{1};
  /// Flight-log anchors.yaml: each true anchor moved by N(0, sigma^2) per axis
  /// (seeded from `seed`), written with this sigma: a tape-measured prior.
  double log_anchor_prior_sigma_m{0.1};
};

/// "" or the first problem as "estimation.field: reason".
std::string ValidateEstimation(const EstimationSpec& e);

/// Chi-square quantile for dof 1 or 3 (closed-form CDFs inverted by
/// bisection); infinity for probability >= 1.
double ChiSquareGate(int dof, double probability);

}  // namespace quadsmc
