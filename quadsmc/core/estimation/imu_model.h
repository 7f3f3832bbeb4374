// IMU (gyroscope + accelerometer) measurement model, eqs (40)-(41) of
// Xia et al. 2017, with the sensor's range, resolution and rate.
//
//   g_m = w_WB_B + b_g + n_g                         (eq. 40, first line)
//   a_m = R_WB^T (a_WB_W + g e3) + b_a + n_a         (eq. 40, second line; W is z up)
//   d/dt b_g = w_bg,  d/dt b_a = w_ba                (eq. 41)
//
// then each axis is quantised to the LSB and clipped to the full scale.
#pragma once

#include <cstdint>
#include <numbers>

#include "quadsmc/core/estimation/random.h"
#include "quadsmc/core/estimation/true_kinematics.h"

namespace quadsmc::estimation {

/// One inertial channel (three identical axes).
struct ImuAxisSpec {
  double full_scale{0.0};          ///< symmetric range, |output| <= full_scale [unit]
  double lsb{0.0};                 ///< quantisation step [unit]; 0 disables quantisation
  double noise_density{0.0};       ///< white noise density [unit/sqrt(Hz)]
  double bias_random_walk{0.0};    ///< bias random walk density sigma_wb [unit/s/sqrt(Hz)] (eq. 41)
  double initial_bias_sigma{0.0};  ///< 1-sigma of the turn-on bias drawn by InitialState [unit]
};

/// Sensor specification. The defaults are the MPU6000 of Table 5 (Xia et al.
/// 2017) with noise densities from the InvenSense MPU-6000/6050 Product
/// Specification rev. 3.4 (see docs/estimation.md for each number).
struct ImuSpec {
  double rate_hz{1000.0};  ///< output data rate [Hz]; also the noise bandwidth assumed
  double gravity_mps2{9.81};
  ImuAxisSpec gyro{
      .full_scale = 1000.0 * std::numbers::pi / 180.0,       // +-1000 deg/s (Table 5)
      .lsb = 0.030 * std::numbers::pi / 180.0,               // 0.030 deg/s/LSB (Table 5)
      .noise_density = 0.005 * std::numbers::pi / 180.0,     // 0.005 deg/s/sqrt(Hz) (datasheet)
      .bias_random_walk = 3.0e-5,                            // rad/s^2/sqrt(Hz): assumed, not in datasheet
      .initial_bias_sigma = 1.0 * std::numbers::pi / 180.0,  // 1 deg/s: residual after a rest calibration
  };
  ImuAxisSpec accel{
      .full_scale = 8.0 * 9.80665,        // +-8 g (Table 5)
      .lsb = 0.2e-3 * 9.80665,            // 0.2 mg/LSB (Table 5)
      .noise_density = 400e-6 * 9.80665,  // 400 ug/sqrt(Hz) (datasheet)
      .bias_random_walk = 1.0e-3,         // m/s^3/sqrt(Hz): assumed, not in datasheet
      .initial_bias_sigma = 0.05,         // m/s^2 (~5 mg): residual after a 6-position calibration
  };
};

/// One IMU output sample.
struct ImuSample {
  double t_s{0.0};               ///< sample time [s]
  Vec3d gyro_B{Vec3d::Zero()};   ///< g_m [rad/s], in B
  Vec3d accel_B{Vec3d::Zero()};  ///< a_m, specific force [m/s^2], in B
  bool gyro_clipped{false};      ///< some gyro axis hit the full scale
  bool accel_clipped{false};     ///< some accelerometer axis hit the full scale
};

/// Memory of one simulated IMU: biases and the random stream.
struct ImuModelState {
  Vec3d b_g{Vec3d::Zero()};  ///< current gyro bias [rad/s]
  Vec3d b_a{Vec3d::Zero()};  ///< current accelerometer bias [m/s^2]
  double t_last_s{0.0};      ///< time of the previous sample [s]
  bool started{false};
  Rng rng{0};
};

/// Stateless (const) IMU model; all memory is in ImuModelState.
class ImuModel {
 public:
  explicit ImuModel(const ImuSpec& spec = ImuSpec{});

  /// State with biases drawn from N(0, initial_bias_sigma^2) per axis.
  ImuModelState InitialState(std::uint64_t seed) const;
  /// State with given biases (e.g. zero, or a calibration under test).
  ImuModelState InitialState(std::uint64_t seed, const Vec3d& b_g, const Vec3d& b_a) const;

  /// Draws one sample of the true kinematics at time t. The biases random-walk
  /// over t - t_last_s (nothing on the first call); white noise has the variance
  /// noise_density^2 * rate_hz of a sensor sampled at its own bandwidth.
  /// Allocation-free.
  ImuSample Sample(const TrueKinematics& truth, double t, ImuModelState* state) const;

  /// The noise-free, unbiased, unquantised measurement (what eq. 40 reads without b and n).
  Vec3d IdealSpecificForce(const TrueKinematics& truth) const;

  /// Quantise to lsb and clip to +-full_scale (the largest representable
  /// multiple of lsb). Returns true when clipped.
  static bool QuantiseAndClip(const ImuAxisSpec& axis, Vec3d* v);

  const ImuSpec& spec() const { return spec_; }
  double period() const { return 1.0 / spec_.rate_hz; }
  /// Discrete white-noise sigma of one sample [unit].
  double GyroSampleSigma() const { return spec_.gyro.noise_density * std::sqrt(spec_.rate_hz); }
  double AccelSampleSigma() const { return spec_.accel.noise_density * std::sqrt(spec_.rate_hz); }

 private:
  const ImuSpec spec_;
};

}  // namespace quadsmc::estimation
