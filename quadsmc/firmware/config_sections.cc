#include "quadsmc/firmware/config_sections.h"

#include <variant>

namespace quadsmc::firmware {
namespace {

std::vector<float> Float3Of(const float v[3]) { return {v[0], v[1], v[2]}; }

void WriteSmcGains(const SmcGains& smc, ConfigWriter* w) {
  w->Line("  .outer = {");
  w->Floats(4, ".c_1ps = ", "controller.outer.c_1ps", Float3(smc.outer.c), "1/s");
  w->Floats(4, ".k_1ps = ", "controller.outer.k_1ps", Float3(smc.outer.k), "1/s");
  w->Floats(4, ".eta_mps2 = ", "controller.outer.eta_mps2", Float3(smc.outer.eta), "m/s^2");
  w->Floats(4, ".phi_mps = ", "controller.outer.phi_mps", Float3(smc.outer.phi), "m/s");
  w->Line("  },");
  w->Line("  .inner = {");
  w->Floats(4, ".beta_1ps = ", "controller.inner.beta_1ps", Float3(smc.inner.beta), "1/s");
  w->Floats(4, ".lambda_1ps = ", "controller.inner.lambda_1ps", Float3(smc.inner.lambda), "1/s");
  w->Floats(4, ".gamma_radps2 = ", "controller.inner.gamma_radps2", Float3(smc.inner.gamma), "rad/s^2");
  w->Floats(4, ".phi_radps = ", "controller.inner.phi_radps", Float3(smc.inner.phi), "rad/s");
  w->Float(4, ".epsilon = ", "controller.inner.epsilon", smc.inner.epsilon, "-");
  w->Line("  },");
}

// PD and PID share one C struct; the integral gains and limits are written for PID only.
// The outer law's thrust-vector bound; 0 in an entry means "not bounded".
void WriteThrustBound(const quadsmc_thrust_bound& b, ConfigWriter* w) {
  w->Line("  .thrust_bound = {");
  w->Float(4, ".max_tilt_rad = ", "controller.thrust_bound.max_tilt_rad", b.max_tilt_rad, "rad, 0: no tilt bound");
  w->Float(4, ".max_thrust_N = ", "controller.thrust_bound.max_thrust_N", b.max_thrust_N, "N, 0: no thrust bound");
  w->Line("  },");
}

void WriteGeometricGains(const quadsmc_geometric_gains& g, bool pid, ConfigWriter* w) {
  w->Line("  .geometric = {");
  w->Floats(4, ".kp_1ps2 = ", "controller.geometric.kp_1ps2", Float3Of(g.kp_1ps2), "1/s^2");
  w->Floats(4, ".kd_1ps = ", "controller.geometric.kd_1ps", Float3Of(g.kd_1ps), "1/s");
  if (pid) {
    w->Floats(4, ".ki_1ps3 = ", "controller.geometric.ki_1ps3", Float3Of(g.ki_1ps3), "1/s^3, 0: off");
    w->Floats(4, ".integral_limit_mps2 = ", "controller.geometric.integral_limit_mps2", Float3Of(g.integral_limit_mps2),
              "m/s^2, |ki i_x| bound");
  }
  w->Floats(4, ".kR_1ps2 = ", "controller.geometric.kR_1ps2", Float3Of(g.kR_1ps2), "1/s^2");
  w->Floats(4, ".kw_1ps = ", "controller.geometric.kw_1ps", Float3Of(g.kw_1ps), "1/s");
  if (pid) {
    w->Floats(4, ".kI_1ps3 = ", "controller.geometric.kI_1ps3", Float3Of(g.kI_1ps3), "1/s^3, 0: off");
    w->Floats(4, ".integral_limit_radps2 = ", "controller.geometric.integral_limit_radps2",
              Float3Of(g.integral_limit_radps2), "rad/s^2, |kI i_R| bound");
  }
  w->Line("  },");
}

void WriteVehicle(const VehicleParams& veh, const quadsmc_controller_params& p, ConfigWriter* w) {
  w->Line("  .vehicle = {");
  w->Float(4, ".mass_kg = ", "controller.vehicle.mass_kg", veh.mass_kg, "kg");
  w->Floats(4, ".inertia_B_kgm2 = ", "controller.vehicle.inertia_B_kgm2", Float33(veh.inertia_B_kgm2),
            "kg m^2, row-major", 3);
  // The laws' world-frame drag model: K plus the rotor drag D, as NominalModelOf gives the C++ laws.
  w->Floats(4, ".drag_Ns_per_m = ", "controller.vehicle.drag_Ns_per_m",
            Float3(Vec3d(veh.drag_Ns_per_m + veh.rotor_drag_B_Ns_per_m)), "N s/m, K + rotor drag D");
  w->Float(4, ".gravity_mps2 = ", "controller.vehicle.gravity_mps2", veh.gravity_mps2, "m/s^2");
  w->Float(4, ".arm_length_m = ", "controller.vehicle.arm_length_m", veh.arm_length_m, "m");
  w->Float(4, ".yaw_moment_per_thrust_m = ", "controller.vehicle.yaw_moment_per_thrust_m", veh.yaw_moment_per_thrust_m,
           "m");
  w->Int(4, ".motor_limits_enabled = ", "controller.vehicle.motor_limits_enabled", p.vehicle.motor_limits_enabled,
         "0/1");
  w->Float(4, ".motor_thrust_min_N = ", "controller.vehicle.motor_thrust_min_N", p.vehicle.motor_thrust_min_N,
           "N, 0 when limits are off");
  w->Float(4, ".motor_thrust_max_N = ", "controller.vehicle.motor_thrust_max_N", p.vehicle.motor_thrust_max_N,
           "N, 0 when limits are off");
  w->Line("  },");
}

void WriteTiming(const LoopRates& rates, const CascadeSettings& cs, const quadsmc_controller_params& p,
                 ConfigWriter* w) {
  w->Line("  .timing = {");
  w->Float(4, ".outer_rate_hz = ", "controller.timing.outer_rate_hz", rates.outer_hz, "Hz");
  w->Float(4, ".inner_rate_hz = ", "controller.timing.inner_rate_hz", rates.inner_hz, "Hz");
  w->Float(4, ".rate_filter_time_constant_s = ", "controller.timing.rate_filter_time_constant_s",
           cs.rate_filter_time_constant_s, "s");
  w->Int(4, ".rate_source = ", "controller.timing.rate_source", p.timing.rate_source, "0 numerical, 1 feedforward");
  w->Int(4, ".propagate_attitude_reference = ", "controller.timing.propagate_attitude_reference",
         p.timing.propagate_attitude_reference, "0/1");
  w->Line("  },");
}

// Writes the absence of `what` as a comment and a `QUADSMC_CONFIG_HAS_... 0` macro.
void NoteAbsent(const std::string& what, const std::string& why, std::vector<std::string>* absent, ConfigWriter* w) {
  absent->push_back(what);
  w->Line("/* " + what + ": absent (" + why + "); no values are written for it. */");
  w->Line("#define " + HasMacroName(what) + " 0");
}

void NotePresent(const std::string& what, ConfigWriter* w) { w->Line("#define " + HasMacroName(what) + " 1"); }

void WriteAnchors(const std::vector<io::CalibratedAnchor>& anchors, ConfigWriter* w) {
  NotePresent("anchors", w);
  w->Line("#define QUADSMC_CONFIG_ANCHOR_COUNT " + std::to_string(anchors.size()));
  w->Line("typedef struct {");
  w->Line("  int id;");
  w->Line("  float position_W_m[3];        /* anchor position in W [m] */");
  w->Line("  int has_range_bias;           /* 0: not estimated; range_bias_m is then not a value */");
  w->Line("  float range_bias_m;           /* measured range = true distance + bias [m] */");
  w->Line("  int has_position_sigma;       /* 0: not in the calibration file */");
  w->Line("  float position_sigma_m[3];    /* 1-sigma per axis [m] (estimator noise) */");
  w->Line("  int has_range_bias_sigma;");
  w->Line("  float range_bias_sigma_m;     /* 1-sigma [m] (estimator noise) */");
  w->Line("} quadsmc_config_anchor;");
  w->Line("static const quadsmc_config_anchor quadsmc_config_anchors[QUADSMC_CONFIG_ANCHOR_COUNT] = {");
  for (std::size_t i = 0; i < anchors.size(); ++i) {
    const io::CalibratedAnchor& a = anchors[i];
    const std::string pre = "anchors[" + std::to_string(i) + "].";
    w->Line("  {");
    w->Int(4, ".id = ", pre + "id", a.id, "-");
    w->Floats(4, ".position_W_m = ", pre + "position_W_m", Float3(a.p_WA_m), "m");
    w->Int(4, ".has_range_bias = ", pre + "has_range_bias", a.range_bias_m ? 1 : 0, "0/1");
    if (a.range_bias_m) w->Float(4, ".range_bias_m = ", pre + "range_bias_m", *a.range_bias_m, "m");
    w->Int(4, ".has_position_sigma = ", pre + "has_position_sigma", a.position_sigma_m ? 1 : 0, "0/1");
    if (a.position_sigma_m) {
      w->Floats(4, ".position_sigma_m = ", pre + "position_sigma_m", Float3(*a.position_sigma_m), "m");
    }
    w->Int(4, ".has_range_bias_sigma = ", pre + "has_range_bias_sigma", a.range_bias_sigma_m ? 1 : 0, "0/1");
    if (a.range_bias_sigma_m) {
      w->Float(4, ".range_bias_sigma_m = ", pre + "range_bias_sigma_m", *a.range_bias_sigma_m, "m");
    }
    w->Line("  },");
  }
  w->Line("};");
}

// One optional calibrated value as `static const float quadsmc_config_<part>_<name>[N]`, or its absence.
void WriteOptionalScalar(const std::string& part, const std::string& name, const std::optional<double>& v,
                         const std::string& unit, std::vector<std::string>* absent, ConfigWriter* w) {
  const std::string what = part + "." + name;
  if (!v) return NoteAbsent(what, "not in the calibration file", absent, w);
  NotePresent(what, w);
  w->Line("static const float quadsmc_config_" + part + "_" + name + "[1] = {");
  w->Float(2, "", what, *v, unit);
  w->Line("};");
}

void WriteOptionalVec3(const std::string& part, const std::string& name, const std::optional<Vec3d>& v,
                       const std::string& unit, std::vector<std::string>* absent, ConfigWriter* w) {
  const std::string what = part + "." + name;
  if (!v) return NoteAbsent(what, "not in the calibration file", absent, w);
  NotePresent(what, w);
  w->Line("static const float quadsmc_config_" + part + "_" + name + "[3] =");
  w->Floats(2, "", what, Float3(*v), unit);
}

void WriteOptionalAnisotropy(const std::string& name, const std::optional<io::TagAnisotropy>& c,
                             const std::string& unit, std::vector<std::string>* absent, ConfigWriter* w) {
  const std::string what = "range_model." + name;
  if (!c) return NoteAbsent(what, "not in the calibration file", absent, w);
  NotePresent(what, w);
  w->Line("static const float quadsmc_config_range_model_" + name + "[5] =");
  w->Floats(2, "", what, std::vector<float>(c->data(), c->data() + c->size()), unit);
}

void WriteOptionalMat3(const std::string& part, const std::string& name, const std::optional<Mat3d>& v,
                       std::vector<std::string>* absent, ConfigWriter* w) {
  const std::string what = part + "." + name;
  if (!v) return NoteAbsent(what, "not in the calibration file: the identity was assumed", absent, w);
  NotePresent(what, w);
  w->Line("static const float quadsmc_config_" + part + "_" + name + "[3][3] =");
  w->Floats(2, "", what, Float33(*v), "-, calibrated = matrix (measured - bias), row-major", 3);
}

void WriteRangeModel(const io::CalibratedRangeModel& r, std::vector<std::string>* absent, ConfigWriter* w) {
  WriteOptionalScalar("range_model", "scale", r.scale, "-, rho = (1 + scale) |p_WA - p_WT| + bias", absent, w);
  WriteOptionalScalar("range_model", "scale_sigma", r.scale_sigma, "-", absent, w);
  WriteOptionalVec3("range_model", "tag_offset_B_m", r.tag_offset_B_m, "m, tag lever arm in B", absent, w);
  WriteOptionalVec3("range_model", "tag_offset_sigma_m", r.tag_offset_sigma_m, "m", absent, w);
  WriteOptionalAnisotropy("tag_anisotropy_B_m", r.tag_anisotropy_B_m,
                          "m, range += c . Y2(u_T), u_T unit tag->anchor in B: sqrt15 xy, sqrt15 yz, sqrt5/2 "
                          "(3zz-1), sqrt15 xz, sqrt15/2 (xx-yy)",
                          absent, w);
  WriteOptionalAnisotropy("tag_anisotropy_sigma_m", r.tag_anisotropy_sigma_m, "m", absent, w);
}

void WriteImu(const io::CalibratedImu& m, std::vector<std::string>* absent, ConfigWriter* w) {
  WriteOptionalVec3("imu", "gyro_bias_B_radps", m.gyro_bias_B_radps, "rad/s", absent, w);
  WriteOptionalVec3("imu", "gyro_bias_sigma_radps", m.gyro_bias_sigma_radps, "rad/s, 1-sigma (estimator noise)", absent,
                    w);
  WriteOptionalVec3("imu", "accel_bias_B_mps2", m.accel_bias_B_mps2, "m/s^2", absent, w);
  WriteOptionalVec3("imu", "accel_bias_sigma_mps2", m.accel_bias_sigma_mps2, "m/s^2, 1-sigma (estimator noise)", absent,
                    w);
  WriteOptionalMat3("imu", "accel_matrix", m.accel_matrix, absent, w);
  WriteOptionalMat3("imu", "gyro_matrix", m.gyro_matrix, absent, w);
}

}  // namespace

void WriteControllerSection(const ControllerGains& gains, const quadsmc_controller_params& params,
                            const VehicleParams& vehicle, const LoopRates& rates, const CascadeSettings& cascade,
                            ConfigWriter* w) {
  w->Line("static const quadsmc_controller_params quadsmc_config_controller = {");
  // One schema for every kind: controller_kind says which gain struct the C code reads;
  // the other is left out (zero) of the initialiser.
  w->Int(2, ".controller_kind = ", "controller.controller_kind", params.controller_kind, "0 smc, 1 pd, 2 pid");
  if (const auto* smc = std::get_if<SmcGains>(&gains)) {
    WriteSmcGains(*smc, w);
  } else {
    WriteGeometricGains(params.geometric, std::holds_alternative<PidGains>(gains), w);
  }
  WriteThrustBound(params.thrust_bound, w);
  WriteVehicle(vehicle, params, w);
  WriteTiming(rates, cascade, params, w);
  w->Line("};");
  w->Line("");
}

std::vector<std::string> WriteCalibrationSection(const std::optional<io::CalibrationFile>& calibration,
                                                 ConfigWriter* w) {
  std::vector<std::string> absent;
  if (!calibration) {
    NoteAbsent("calibration", "no --calibration given", &absent, w);
    return absent;
  }
  if (calibration->anchors.empty()) {
    NoteAbsent("anchors", "not in the calibration file", &absent, w);
  } else {
    WriteAnchors(calibration->anchors, w);
  }
  w->Line("");
  if (!calibration->range_model) {
    NoteAbsent("range_model", "not in the calibration file", &absent, w);
  } else {
    WriteRangeModel(*calibration->range_model, &absent, w);
  }
  w->Line("");
  if (!calibration->imu) {
    NoteAbsent("imu", "not in the calibration file", &absent, w);
  } else {
    WriteImu(*calibration->imu, &absent, w);
  }
  return absent;
}

}  // namespace quadsmc::firmware
