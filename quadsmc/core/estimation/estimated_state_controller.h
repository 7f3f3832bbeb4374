// The controller on estimated state: a FlightController (quadsmc/core/closed_loop.h)
// that wraps a perfect-state one. From the true plant state handed in by the
// loop it samples the simulated sensors (IMU, UWB, magnetometer), runs the
// Section 5 estimators of Xia et al. 2017 at their rates, and hands the
// estimate to the wrapped controller:
//  - every inner step (the IMU rate, 1 kHz): one IMU sample, EKF predict and
//    complementary-filter step, then the wrapped InnerStep on the estimate;
//  - every outer step (the UWB rate, 100 Hz): one UWB slot, the range KF,
//    multilateration and EKF position update (or one EKF update per range),
//    then the wrapped OuterStep on the estimate.
//
// The IMU sample that covers [t - dt, t] is built from the true state at its
// two ends, so the plant is untouched: specific force from the velocity
// difference, f_B = R_WB(t-dt)^T ((v(t) - v(t-dt))/dt + g e3), angular rate
// from the attitude difference, w_B = Log(R_WB(t-dt)^T R_WB(t)) / dt. With the
// sample held over the step (the EKF's eq. 46 convention) the velocity and
// attitude propagate exactly; the residual position error is O(jerk dt^3).
//
// Sensor latency: the IMU sample and the UWB ranges handed to the estimators
// at t are those of the true state imu_periods and uwb_periods inner steps
// earlier (a ring of past true states; before t = 0 the vehicle was at its
// initial state). The estimators do not know the latency, as a filter that
// fuses data on arrival does not; the diagnostics compare with the truth at t.
//
// Everything a step changes lives in Memory, which every step (inner included)
// receives by pointer: the estimator state, the diagnostics that accumulate
// over the run and, when recording, the sensor record. The controller object
// holds configuration only. Every advance is keyed on the time stamp, so
// repeated calls at the same t are no-ops (deterministic whatever the loop
// does). No heap allocation per step when the record is reserved up front.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Cholesky>

#include "quadsmc/core/cascade_controller.h"
#include "quadsmc/core/estimation/estimation_spec.h"
#include "quadsmc/core/estimation/multilateration.h"
#include "quadsmc/core/quadrotor_plant.h"
#include "quadsmc/core/simulator.h"

namespace quadsmc {

/// One truth row of a simulated flight: the pose of B in W.
struct TruthRow {
  double t_s{0.0};
  Vec3d p_WB{Vec3d::Zero()};
  Eigen::Quaterniond q_WB{Eigen::Quaterniond::Identity()};
};

/// Receives a recording flight's sensor samples as they are made
/// (SensorRecord::sink), so that a long flight's record need not be held in
/// memory. Calls come in time order.
class SensorSink {
 public:
  virtual ~SensorSink() = default;
  virtual void Imu(const estimation::ImuSample& sample) = 0;
  virtual void Uwb(const estimation::UwbRange& range) = 0;
  virtual void Truth(const TruthRow& row) = 0;
};

/// What a simulated flight's sensors produced (input of the flight-log
/// writer) and per-UWB-step estimator diagnostics. Reserve() before the run.
struct SensorRecord {
  std::vector<estimation::ImuSample> imu;
  std::vector<estimation::UwbRange> uwb;
  std::vector<TruthRow> truth;
  /// NEES of the 15-dim error state after each UWB step, against the true
  /// state and the IMU model's true biases.
  std::vector<double> nees_t, nees;
  long ekf_updates_accepted{0};
  long ekf_updates_rejected{0};
  long multilateration_failures{0};
  /// Not owned. When set, the IMU, UWB and truth samples go to the sink, and
  /// imu, uwb, truth, nees_t and nees stay empty (the counts are still kept).
  SensorSink* sink{nullptr};

  void Reserve(double duration_s, double imu_hz, double uwb_hz, int n_anchors) {
    if (sink != nullptr) return;
    const auto n_imu = static_cast<std::size_t>(duration_s * imu_hz + 4);
    const auto n_uwb = static_cast<std::size_t>(duration_s * uwb_hz + 4);
    imu.reserve(n_imu);
    uwb.reserve(n_uwb * static_cast<std::size_t>(n_anchors));
    truth.reserve(n_uwb);
    nees_t.reserve(n_uwb);
    nees.reserve(n_uwb);
  }
  void Add(const estimation::ImuSample& s) {
    if (sink != nullptr) {
      sink->Imu(s);
    } else {
      imu.push_back(s);
    }
  }
  void Add(const estimation::UwbRange& r) {
    if (sink != nullptr) {
      sink->Uwb(r);
    } else {
      uwb.push_back(r);
    }
  }
  void Add(const TruthRow& x) {
    if (sink != nullptr) {
      sink->Truth(x);
    } else {
      truth.push_back(x);
    }
  }
  void AddNees(double t, double value) {
    if (sink != nullptr) return;
    nees_t.push_back(t);
    nees.push_back(value);
  }
};

/// Sensor latency in whole inner (IMU) periods.
struct SensorLatencyPeriods {
  int imu{0};
  int uwb{0};
};

/// Estimator and sensor memory of one flight, with what the flight reports.
struct EstimatorMemory {
  bool started{false};
  double t_last_s{0.0};
  RigidBodyState truth_last;  ///< true state at t_last_s (for the IMU sample)
  estimation::ImuModelState imu;
  estimation::UwbModelState uwb;
  estimation::Rng mag_rng{0};
  estimation::EkfState ekf;
  estimation::ComplementaryFilterState cf;
  estimation::RangeKfState range_kf;
  std::array<estimation::UwbRange, estimation::kMaxAnchors> ranges{};
  std::array<bool, estimation::kMaxAnchors> ranged{};  ///< anchor ranged in this UWB slot
  Vec3d gyro_last{Vec3d::Zero()};                      ///< last gyro sample [rad/s]
  RigidBodyState estimate;                             ///< what the wrapped controller sees
  long consecutive_gated{0};                           ///< current run of rejected EKF updates
  std::vector<RigidBodyState> truth_history;           ///< ring of past true states (sensor latency only)
  std::size_t history_newest{0};                       ///< index of the newest entry in truth_history
  EstimatorDiagnostics diagnostics;                    ///< accumulates over the run
  SensorRecord record;  ///< filled only by a recording controller; Reserve() it before the run
};

template <class Inner>
class EstimatedStateController {
 public:
  struct Memory {
    typename Inner::Memory inner{};
    EstimatorMemory est{};
  };

  /// @param feed_estimate false: sensors and estimators run and are recorded
  ///   but the wrapped controller reads the true state (a perfect-state
  ///   flight that still writes a flight log).
  /// @param record_sensors true: every sample, truth row and NEES is appended
  ///   to Memory::est.record (reserve it before the run to avoid allocation).
  /// @param latency age of the sensor data the estimators receive.
  EstimatedStateController(const Inner& inner, const EstimationSpec& spec, double gravity, bool feed_estimate = true,
                           bool record_sensors = false, SensorLatencyPeriods latency = {})
      : inner_(inner),
        spec_(spec),
        imu_model_(WithGravity(spec.imu, gravity)),
        uwb_model_(spec.anchors, spec.uwb),
        ekf_(MakeEkfParams(spec, gravity)),
        cf_(MakeCfParams(spec, gravity)),
        range_kf_(spec.range_kf),
        feed_estimate_(feed_estimate),
        record_sensors_(record_sensors),
        latency_(latency) {}

  void OuterStep(double t, const RigidBodyState& x, const FlatReference& ref, Memory* mem) const {
    Advance(t, x, &mem->est);
    FuseUwb(t, x, &mem->est);
    inner_.OuterStep(t, feed_estimate_ ? mem->est.estimate : x, ref, &mem->inner);
  }

  void AttitudeOnlyStep(double t, const AttitudeReference& att, Memory* mem) const {
    inner_.AttitudeOnlyStep(t, att, &mem->inner);
  }

  CascadeCommand InnerStep(double t, const RigidBodyState& x, Memory* mem) const {
    Advance(t, x, &mem->est);
    return inner_.InnerStep(t, feed_estimate_ ? mem->est.estimate : x, &mem->inner);
  }

  const Inner& inner() const { return inner_; }
  const estimation::UwbModel& uwb_model() const { return uwb_model_; }

 private:
  static estimation::ImuSpec WithGravity(estimation::ImuSpec s, double g) {
    s.gravity_mps2 = g;
    return s;
  }
  static estimation::ComplementaryFilterParams MakeCfParams(const EstimationSpec& s, double g) {
    estimation::ComplementaryFilterParams p = s.complementary;
    p.gravity_mps2 = g;
    p.m_W = s.magnetometer.m_W;
    if (!s.magnetometer.enabled) p.k_mag = 0.0;
    return p;
  }
  static estimation::EkfParams MakeEkfParams(const EstimationSpec& s, double g) {
    estimation::EkfParams p = estimation::EkfParams::FromImuSpec(s.imu);
    p.gravity_mps2 = g;
    p.tag_offset_B_m = s.uwb.tag_offset_B_m;
    p.tag_anisotropy_B_m = s.uwb.tag_anisotropy_B_m;
    p.nis_gate = ChiSquareGate(s.estimator == EstimatorKind::kEkfRanges ? 1 : 3, s.gate_probability);
    return p;
  }

  void Start(double t, const RigidBodyState& x, EstimatorMemory* m) const {
    const std::uint64_t seed = spec_.seed;
    // Independent streams per sensor (splitmix64 decorrelates nearby seeds).
    m->imu = spec_.random_turn_on_bias ? imu_model_.InitialState(4 * seed + 0)
                                       : imu_model_.InitialState(4 * seed + 0, Vec3d::Zero(), Vec3d::Zero());
    m->uwb = uwb_model_.InitialState(4 * seed + 1);
    m->mag_rng = estimation::Rng(4 * seed + 2);
    const Eigen::Quaterniond q(x.R_WB);
    m->ekf = ekf_.InitialState(t, x.p_WB, x.v_WB_W, q, spec_.initial_sigmas);
    m->cf = estimation::ComplementaryFilterState{};
    m->cf.t_s = t;
    m->cf.q_WB = q;
    m->range_kf = estimation::RangeKfState{};
    m->truth_last = x;
    m->t_last_s = t;
    m->gyro_last = x.w_WB_B;
    m->estimate = x;
    if (latency_.imu > 0 || latency_.uwb > 0) {
      m->truth_history.assign(static_cast<std::size_t>(std::max(latency_.imu, latency_.uwb)) + 1, x);
      m->history_newest = 0;
    }
    m->started = true;
  }

  /// The true state `periods` inner steps before the newest one recorded.
  static const RigidBodyState& Delayed(const EstimatorMemory& m, int periods) {
    const std::size_t n = m.truth_history.size();
    return m.truth_history[(m.history_newest + n - static_cast<std::size_t>(periods)) % n];
  }

  /// Brings the estimate to time t with one IMU sample over [t_last_s, t].
  void Advance(double t, const RigidBodyState& x_now, EstimatorMemory* m) const {
    if (!m->started) {
      Start(t, x_now, m);
      return;
    }
    const double dt = t - m->t_last_s;
    if (!(dt > 1e-12)) return;
    if (!m->truth_history.empty()) {
      m->history_newest = (m->history_newest + 1) % m->truth_history.size();
      m->truth_history[m->history_newest] = x_now;
    }
    const RigidBodyState& x = latency_.imu > 0 ? Delayed(*m, latency_.imu) : x_now;
    const RigidBodyState& x0 = m->truth_last;
    estimation::TrueKinematics k;
    k.p_WB = x0.p_WB;
    k.v_WB_W = x0.v_WB_W;
    k.R_WB = x0.R_WB;
    k.w_WB_B = LogSO3(x0.R_WB.transpose() * x.R_WB) / dt;
    k.a_WB_W = (x.v_WB_W - x0.v_WB_W) / dt;
    const estimation::ImuSample s = imu_model_.Sample(k, m->t_last_s, &m->imu);
    if (record_sensors_) m->record.Add(s);
    EstimatorDiagnostics& diag = m->diagnostics;
    ++diag.imu_samples;
    if (s.gyro_clipped) ++diag.gyro_clipped_samples;
    if (s.accel_clipped) ++diag.accel_clipped_samples;

    ekf_.Predict(&m->ekf, s, dt);
    if (spec_.magnetometer.enabled) {
      const Vec3d m_B =
          x.R_WB.transpose() * spec_.magnetometer.m_W.normalized() +
          spec_.magnetometer.noise_sigma * Vec3d(m->mag_rng.Normal(), m->mag_rng.Normal(), m->mag_rng.Normal());
      cf_.Update(&m->cf, s, dt, &m_B);
    } else {
      cf_.Update(&m->cf, s, dt, nullptr);
    }
    m->gyro_last = s.gyro_B;
    m->truth_last = x;
    m->t_last_s = t;
    Publish(m);
  }

  void Publish(EstimatorMemory* m) const {
    m->estimate.p_WB = m->ekf.p_WB;
    m->estimate.v_WB_W = m->ekf.v_WB_W;
    if (spec_.attitude == AttitudeSource::kEkf) {
      m->estimate.R_WB = m->ekf.R_WB();
      m->estimate.w_WB_B = m->gyro_last - m->ekf.b_g;
    } else {
      m->estimate.R_WB = m->cf.R_WB();
      m->estimate.w_WB_B = m->gyro_last - m->cf.b_g;
    }
  }

  void Count(const estimation::EkfUpdateResult& r, EstimatorMemory* m) const {
    m->consecutive_gated = r.accepted ? 0 : m->consecutive_gated + 1;
    EstimatorDiagnostics& diag = m->diagnostics;
    (r.accepted ? diag.updates_accepted : diag.updates_gated)++;
    diag.max_consecutive_gated = std::max(diag.max_consecutive_gated, m->consecutive_gated);
    if (!record_sensors_) return;
    (r.accepted ? m->record.ekf_updates_accepted : m->record.ekf_updates_rejected)++;
  }

  /// One UWB slot at time t (the outer rate) and its fusion.
  void FuseUwb(double t, const RigidBodyState& x, EstimatorMemory* m) const {
    const RigidBodyState& x_uwb = latency_.uwb > 0 ? Delayed(*m, latency_.uwb) : x;
    estimation::TrueKinematics k;
    k.p_WB = x_uwb.p_WB;
    k.v_WB_W = x_uwb.v_WB_W;
    k.R_WB = x_uwb.R_WB;
    k.w_WB_B = x_uwb.w_WB_B;
    const int n = uwb_model_.Sample(k, t, &m->uwb, std::span<estimation::UwbRange>(m->ranges));
    const auto& anchors = uwb_model_.anchors();
    if (record_sensors_) {
      for (int i = 0; i < n; ++i) m->record.Add(m->ranges[static_cast<std::size_t>(i)]);
      m->record.Add(TruthRow{t, x.p_WB, Eigen::Quaterniond(x.R_WB).normalized()});
    }
    if (spec_.estimator == EstimatorKind::kEkfRanges) {
      for (int i = 0; i < n; ++i) {
        const estimation::UwbRange& r = m->ranges[static_cast<std::size_t>(i)];
        const auto& a = anchors[static_cast<std::size_t>(r.anchor_index)];
        const estimation::EkfUpdateResult res =
            ekf_.UpdateRange(&m->ekf, a.p_WA, r.range_m, a.range_bias_m, spec_.uwb.noise_variance_m2);
        Count(res, m);
      }
    } else if (n > 0) {
      range_kf_.Predict(&m->range_kf);
      for (int i = 0; i < n; ++i) {
        const estimation::UwbRange& r = m->ranges[static_cast<std::size_t>(i)];
        range_kf_.Update(&m->range_kf, r.anchor_index, r.range_m);
      }
      // Every anchor with a filtered range takes part (a dropped anchor keeps
      // its predicted range for a while, as eq. 38 does).
      std::array<Vec3d, estimation::kMaxAnchors> p_WA;
      std::array<double, estimation::kMaxAnchors> dis;
      int used = 0;
      for (int i = 0; i < uwb_model_.num_anchors(); ++i) {
        const auto ui = static_cast<std::size_t>(i);
        if (!m->range_kf.initialised[ui]) continue;
        p_WA[static_cast<std::size_t>(used)] = anchors[ui].p_WA;
        dis[static_cast<std::size_t>(used)] = m->range_kf.dis[ui] - anchors[ui].range_bias_m;
        ++used;
      }
      estimation::MultilaterationOptions opt;
      opt.range_sigma_m = spec_.multilateration_range_sigma_m;
      opt.has_prior = true;
      opt.prior_p_W = m->ekf.p_WB + m->ekf.R_WB() * spec_.uwb.tag_offset_B_m;
      const auto sol =
          estimation::Multilaterate(std::span<const Vec3d>(p_WA.data(), static_cast<std::size_t>(used)),
                                    std::span<const double>(dis.data(), static_cast<std::size_t>(used)), opt);
      if (estimation::Succeeded(sol.status)) {
        Count(ekf_.UpdatePosition(&m->ekf, sol.p_W, sol.covariance), m);
      } else {
        if (record_sensors_) ++m->record.multilateration_failures;
        ++m->diagnostics.multilateration_failures;
      }
    }
    Publish(m);
    EstimatorDiagnostics& diag = m->diagnostics;
    ++diag.uwb_steps;
    diag.sum_sq_position_error_m2 += (x.p_WB - m->estimate.p_WB).squaredNorm();
    diag.sum_sq_velocity_error_m2ps2 += (x.v_WB_W - m->estimate.v_WB_W).squaredNorm();
    diag.sum_sq_attitude_error_rad2 += LogSO3(m->estimate.R_WB.transpose() * x.R_WB).squaredNorm();
    diag.sum_velocity_sigma_mps +=
        std::sqrt(std::max(0.0, m->ekf.P.block<3, 3>(estimation::kIdxV, estimation::kIdxV).trace() / 3.0));
    if (record_sensors_ && m->record.sink == nullptr) m->record.AddNees(t, Nees(x, *m));
  }

  /// dx^T P^-1 dx with dx = truth (-) estimate, biases from the IMU model.
  double Nees(const RigidBodyState& x, const EstimatorMemory& m) const {
    estimation::EkfState truth = m.ekf;
    truth.p_WB = x.p_WB;
    truth.v_WB_W = x.v_WB_W;
    truth.q_WB = Eigen::Quaterniond(x.R_WB).normalized();
    truth.b_a = m.imu.b_a;
    truth.b_g = m.imu.b_g;
    const estimation::ErrorVec dx = estimation::Ekf::Difference(truth, m.ekf);
    return dx.dot(m.ekf.P.ldlt().solve(dx));
  }

  const Inner inner_;
  const EstimationSpec spec_;
  const estimation::ImuModel imu_model_;
  const estimation::UwbModel uwb_model_;
  const estimation::Ekf ekf_;
  const estimation::ComplementaryFilter cf_;
  const estimation::RangeKf range_kf_;
  const bool feed_estimate_;
  const bool record_sensors_;
  const SensorLatencyPeriods latency_;
};

}  // namespace quadsmc
