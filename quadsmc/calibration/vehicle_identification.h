// Vehicle identification from a flight log with motor commands, IMU and pose
// (docs/calibration.md, "Vehicle identification"): Ceres estimates the
// parameters the simulator and the controllers use, with sigmas and a report
// of which parameters the manoeuvres excited and which stayed at their prior.
#pragma once

#include <string>
#include <vector>

#include "quadsmc/core/vehicle.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

struct VehicleIdOptions {
  double window_s{0.02};  ///< [s] length of the equation-error windows (whole IMU samples)
  /// [kg] > 0: the mass is known and the commands' thrust gain is estimated;
  /// <= 0: the commands are true thrusts (gain 1) and the mass is estimated.
  double known_mass_kg{0.0};
  bool estimate_products{true};             ///< products of inertia J_xy, J_xz, J_yz
  bool estimate_motor_time_constant{true};  ///< first-order motor lag tau
  bool estimate_com_offset{true};           ///< centre of mass x, y in B
  /// The frame of the fitted linear drag (one drag model per fit; the two
  /// are the same force for an isotropic drag). true: the rotor drag D,
  /// F = -R_WB D R_WB^T v (rotor_drag_Ns_per_m); false: the world-frame K of
  /// eq. (3), F = -K v (drag_Ns_per_m).
  bool drag_in_body_frame{true};
  // Priors (1-sigma) that keep unexcited parameters finite; wide enough not
  // to pull an excited one (docs/calibration.md gives the reasoning).
  double thrust_gain_prior_rel_sigma{0.5};        ///< of g / median(sum T_i)
  double drag_prior_sigma_per_s{1.0};             ///< [1/s] on D/m (or K/m), centred on 0
  double inertia_prior_rel_sigma{1.0};            ///< of the prior m l^2 (1/2, 1/2, 1)
  double product_prior_rel_sigma{0.1};            ///< of the mean prior diagonal, centred on 0
  double yaw_moment_prior_rel_sigma{0.5};         ///< of log.yaml's k_Q
  double com_prior_sigma_m{0.05};                 ///< [m], centred on 0
  double motor_time_constant_prior_sigma_s{0.1};  ///< [s], centred on 0
  double accel_bias_prior_sigma_mps2{0.5};        ///< [m/s^2]
  double gyro_bias_prior_sigma_radps{0.05};       ///< [rad/s]
  /// Posterior / prior sigma below this: "excited"; above at_prior_ratio:
  /// "at prior" (not identified); between: "weak".
  double excited_ratio{0.2};
  double at_prior_ratio{0.7};
  double max_pose_gap_s{0.05};  ///< [s] windows over a longer pose gap are dropped
  int max_iterations{100};
  int num_threads{2};
};

/// One identified parameter, in the units of its name.
struct IdentifiedParameter {
  std::string name;
  double estimate{};
  double sigma{};  ///< posterior 1-sigma
  double prior{};
  double prior_sigma{};
  std::string status;  ///< "excited" | "weak" | "at prior"
  double Ratio() const { return prior_sigma > 0.0 ? sigma / prior_sigma : 0.0; }
};

struct VehicleIdentification {
  VehicleParams vehicle;  ///< in the vehicle-file schema (motor limits off)
  std::vector<IdentifiedParameter> parameters;
  double motor_time_constant_s{};
  double motor_time_constant_sigma_s{};
  /// The flight determined the lag (status excited). The vehicle carries it
  /// (motors.time_constant_s) when it is also above 3 sigma; when not
  /// resolved, a warning says so and the vehicle has no lag.
  bool motor_time_constant_resolved{false};
  Vec3d com_offset_B_m{Vec3d::Zero()};  ///< z is not identified (held at 0)
  Vec3d force_residual_sigma_mps2{Vec3d::Zero()};
  Vec3d angular_residual_sigma_radps2{Vec3d::Zero()};
  int windows{};
  int windows_dropped{};
  std::vector<std::string> warnings;
  std::string report_markdown;

  /// The parameter called `name` (nullptr when absent).
  const IdentifiedParameter* Find(const std::string& name) const;
};

/// Identifies the vehicle from a log with motors.csv, imu.csv and truth.csv.
/// @throws io::InputError when the log lacks one of them (naming the file) or
///   they do not overlap in time; std::runtime_error when the solver fails.
VehicleIdentification RunVehicleIdentification(const io::FlightLog& log, const VehicleIdOptions& options = {});

/// The vehicle YAML (ReadVehicle's schema) with an `identification` section:
/// every parameter's estimate, sigma, prior sigma and status.
std::string VehicleIdentificationYaml(const VehicleIdentification& id);

}  // namespace quadsmc::calibration
