#include "quadsmc/io/results_io.h"

#include <cmath>
#include <cstdio>

namespace quadsmc::io {
namespace {

nlohmann::json JsonNumber(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json ErrorJson(const ErrorIndices& e, bool with_tracking_indices) {
  nlohmann::json j = {{"iae", JsonNumber(e.iae)},
                      {"ise", JsonNumber(e.ise)},
                      {"mae", JsonNumber(e.mae)},
                      {"rms_last_half", JsonNumber(e.rms_last_half)}};
  if (with_tracking_indices) {
    j["overshoot"] = JsonNumber(e.overshoot);
    j["settling_time_s"] = JsonNumber(e.settling_time_s);
    j["range"] = {JsonNumber(e.min), JsonNumber(e.max)};
    j["share_within_band"] = JsonNumber(e.share_within_band);
    j["std_dev"] = JsonNumber(e.std_dev);
  }
  return j;
}

}  // namespace

nlohmann::json MetricsToJson(const SimulationResult& r) {
  const RunMetrics& m = r.metrics;
  nlohmann::json j;
  j["diverged"] = r.diverged;
  j["duration_s"] = JsonNumber(r.planned_duration_s);
  j["simulated_s"] = JsonNumber(m.duration_s);
  if (r.diverged) {
    j["diverged_at_s"] = JsonNumber(r.diverged_at_s);
    j["divergence_reason"] = r.divergence_reason;
  }
  const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) j["position"][axes[i]] = ErrorJson(m.position[i], true);
  for (int i = 0; i < 3; ++i) j["attitude"]["e_R" + std::to_string(i + 1)] = ErrorJson(m.attitude[i], false);
  j["attitude"]["norm_rms_last_half"] = JsonNumber(m.attitude_error_rms_last_half);
  j["attitude"]["max_tilt_deg"] = JsonNumber(m.max_tilt_rad * 180.0 / M_PI);
  for (int k = 0; k < 4; ++k) {
    j["inputs"]["u" + std::to_string(k + 1)] = {{"isci", JsonNumber(m.inputs[k].isci)},
                                                {"max_abs", JsonNumber(m.inputs[k].max_abs)},
                                                {"chattering", JsonNumber(m.inputs[k].chattering)}};
  }
  j["motors"]["saturation_share"] = JsonNumber(m.motor_saturation_share);
  if (r.estimation) {
    const EstimatorDiagnostics& d = *r.estimation;
    j["estimation"] = {{"imu_samples", d.imu_samples},
                       {"gyro_clipped_share", JsonNumber(d.GyroClippedShare())},
                       {"accel_clipped_share", JsonNumber(d.AccelClippedShare())},
                       {"updates_accepted", d.updates_accepted},
                       {"updates_gated", d.updates_gated},
                       {"gated_share", JsonNumber(d.GatedShare())},
                       {"max_consecutive_gated", d.max_consecutive_gated},
                       {"multilateration_failures", d.multilateration_failures},
                       {"position_error_rms_m", JsonNumber(d.PositionErrorRms())},
                       {"velocity_error_rms_per_axis_mps", JsonNumber(d.VelocityErrorRmsPerAxis())},
                       {"attitude_error_rms_rad", JsonNumber(d.AttitudeErrorRms())},
                       {"velocity_sigma_mean_mps", JsonNumber(d.MeanVelocitySigma())}};
  }
  return j;
}

const char* LogCsvHeader() {
  return "t,x,y,z,x_d,y_d,z_d,vx,vy,vz,e_px,e_py,e_pz,e_R1,e_R2,e_R3,e_w1,e_w2,e_w3,"
         "smc_s_o1,smc_s_o2,smc_s_o3,smc_s_i1,smc_s_i2,smc_s_i3,qw,qx,qy,qz,u1,u2,u3,u4,T1,T2,T3,T4,tilt_deg,"
         "saturated\n";
}

void AppendLogCsvRow(const LogRow& r, std::string* out) {
  char buf[64];
  const auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.9g,", v);
    *out += buf;
  };
  put(r.t_s);
  for (const Vec3d* v :
       {&r.p_WB, &r.p_WD, &r.v_WB_W, &r.e_p_W, &r.e_R_B, &r.e_w_B, &r.smc_s_outer_mps, &r.smc_s_inner_radps}) {
    for (int i = 0; i < 3; ++i) put((*v)[i]);
  }
  for (int i = 0; i < 4; ++i) put(r.q_WB[i]);
  for (int i = 0; i < 4; ++i) put(r.u[i]);
  for (int i = 0; i < 4; ++i) put(r.motor_thrusts_N[i]);
  put(r.tilt_rad * 180.0 / M_PI);
  *out += r.saturated ? "1\n" : "0\n";
}

std::string LogToCsv(const std::vector<LogRow>& log) {
  std::string out = LogCsvHeader();
  out.reserve(out.size() + log.size() * 400);
  for (const LogRow& r : log) AppendLogCsvRow(r, &out);
  return out;
}

}  // namespace quadsmc::io
