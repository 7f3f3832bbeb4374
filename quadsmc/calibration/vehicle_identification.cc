#include "quadsmc/calibration/vehicle_identification.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <ceres/loss_function.h>
#include <ceres/normal_prior.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "quadsmc/calibration/jacobian_covariance.h"
#include "quadsmc/calibration/robust_stats.h"
#include "quadsmc/calibration/truth_interpolation.h"
#include "quadsmc/calibration/vehicle_identification_residuals.h"
#include "quadsmc/calibration/vehicle_identification_windows.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_writer.h"

namespace quadsmc::calibration {
namespace {

// At most this many solver passes (the motor lag's linearisation point moves between them).
constexpr int kVehicleIdMaxPasses = 8;

// Parameter blocks, each a plain array the problem points into.
struct Params {
  double a_T[1]{};
  double d[3]{};
  double b_a[3]{};
  double j_diag[3]{};
  double j_prod[3]{};
  double k_q[1]{};
  double com[2]{};
  double tau[1]{};
  double b_g[3]{};
};

struct Prior {
  double* block;
  int size;
  std::vector<double> mean, sigma;
};

// The priors and the values they are centred on (also the start of the fit).
struct PriorModel {
  std::vector<Prior> priors;
  double a_T0{};       // [1/kg] thrust gain per mass at hover
  double k_q0{};       // [m] log.yaml's yaw moment per thrust
  Eigen::Vector3d J0;  // [kg m^2 per unit command gain] prior inertia diagonal
};

// The solved problem and the residual sigmas of its last pass.
struct Fit {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::ResidualBlockId> force_ids, moment_ids, prior_ids;
  ceres::Solver::Summary summary;
  Eigen::Vector3d sig_f{Eigen::Vector3d::Constant(0.1)};  // [m/s^2] first guess
  Eigen::Vector3d sig_m{Eigen::Vector3d::Constant(1.0)};  // [rad/s^2] first guess
  bool tau_converged{true};
};

// The mass and the commands' thrust gain c (true thrust = c T_cmd) from the
// fitted a_T: c = 1 unless the mass is given.
struct MassAndGain {
  bool mass_known{};
  double c{}, mass{};
};

std::string Status(double ratio, const VehicleIdOptions& o) {
  if (!(ratio < o.at_prior_ratio)) return "at prior";
  return ratio < o.excited_ratio ? "excited" : "weak";
}

std::string FormatSignificant(double v, int sig = 4) {
  std::ostringstream s;
  s << std::setprecision(sig) << v;
  return s.str();
}

std::string LogFolder(const io::FlightLog& log) { return log.folder.empty() ? "<log>" : log.folder; }

// Motor commands, IMU, pose and the mixer: what the identification needs.
void CheckInputs(const io::FlightLog& log, const std::string& dir) {
  if (!log.motors || log.motors->size() < 2) {
    throw io::InputError(dir + "/motors.csv", 0, "", "missing: vehicle identification needs the motor commands");
  }
  if (log.imu.size() < 2)
    throw io::InputError(dir + "/imu.csv", 0, "", "missing: vehicle identification needs the IMU");
  if (!log.truth || log.truth->size() < 4) {
    throw io::InputError(dir + "/truth.csv", 0, "",
                         "missing: vehicle identification needs a pose source (motion capture in truth.csv)");
  }
  if (!log.meta.arm_length_m || !log.meta.yaw_moment_per_thrust_m) {
    throw io::InputError(dir + "/log.yaml", 0, "arm_length_m", "required with motors.csv");
  }
}

bool IsHeld(const double* b, const Params& x, const VehicleIdOptions& o) {
  return (b == x.j_prod && !o.estimate_products) || (b == x.com && !o.estimate_com_offset) ||
         (b == x.tau && !o.estimate_motor_time_constant);
}

// Sets the start values of x and the priors on its blocks (which point into x).
PriorModel MakePriors(const IdentificationWindows& w, double g, double l, double k_q0, const VehicleIdOptions& o,
                      Params& x) {
  std::vector<double> u_means;
  u_means.reserve(w.force.size());
  for (const auto& f : w.force) u_means.push_back(f.u_mean);
  PriorModel pm;
  const double a_T0 = g / Median(u_means);  // hover: a_T sum T = g
  const double m0 = 1.0 / a_T0;
  const Eigen::Vector3d J0 = m0 * l * l * Eigen::Vector3d(0.5, 0.5, 1.0);
  x.a_T[0] = a_T0;
  for (int i = 0; i < 3; ++i) x.j_diag[i] = J0[i];
  x.k_q[0] = k_q0;
  pm.priors = {
      {x.a_T, 1, {a_T0}, {o.thrust_gain_prior_rel_sigma * a_T0}},
      {x.d, 3, {0, 0, 0}, std::vector<double>(3, o.drag_prior_sigma_per_s)},
      {x.b_a, 3, {0, 0, 0}, std::vector<double>(3, o.accel_bias_prior_sigma_mps2)},
      {x.j_diag,
       3,
       {J0[0], J0[1], J0[2]},
       {o.inertia_prior_rel_sigma * J0[0], o.inertia_prior_rel_sigma * J0[1], o.inertia_prior_rel_sigma * J0[2]}},
      {x.j_prod, 3, {0, 0, 0}, std::vector<double>(3, o.product_prior_rel_sigma * J0.mean())},
      {x.k_q, 1, {k_q0}, {o.yaw_moment_prior_rel_sigma * k_q0}},
      {x.com, 2, {0, 0}, std::vector<double>(2, o.com_prior_sigma_m)},
      {x.tau, 1, {0}, {o.motor_time_constant_prior_sigma_s}},
      {x.b_g, 3, {0, 0, 0}, std::vector<double>(3, o.gyro_bias_prior_sigma_radps)},
  };
  pm.a_T0 = a_T0;
  pm.k_q0 = k_q0;
  pm.J0 = J0;
  return pm;
}

// One pass's problem: every window at the current sigmas (Huber at 3 sigma
// after the first pass) and the priors.
void BuildProblem(const IdentificationWindows& w, double l, const std::vector<Prior>& priors, Params& x, bool huber,
                  const VehicleIdOptions& o, Fit& fit) {
  fit.problem = std::make_unique<ceres::Problem>();
  fit.force_ids.clear();
  fit.moment_ids.clear();
  fit.prior_ids.clear();
  // Huber at 3 sigma once the sigmas come from the data: a glitch in the
  // pose or a motor saturation the log does not show cannot dominate.
  const auto loss = [&]() -> ceres::LossFunction* { return huber ? new ceres::HuberLoss(3.0) : nullptr; };
  for (const auto& f : w.force) {
    fit.force_ids.push_back(fit.problem->AddResidualBlock(
        ForceWindowResidual::Create(f.a_mean, f.u_mean, f.u_rate, f.A, fit.sig_f), loss(), x.a_T, x.d, x.b_a, x.tau));
  }
  for (const auto& m : w.moment) {
    fit.moment_ids.push_back(fit.problem->AddResidualBlock(
        MomentWindowResidual::Create(m.dw_rate, m.P, m.w_mean, m.T_mean, m.T_rate, l, fit.sig_m), loss(), x.j_diag,
        x.j_prod, x.k_q, x.com, x.tau, x.b_g));
  }
  for (const auto& p : priors) {
    Eigen::MatrixXd A = Eigen::VectorXd::Map(p.sigma.data(), p.size).cwiseInverse().asDiagonal();
    const Eigen::VectorXd b = Eigen::VectorXd::Map(p.mean.data(), p.size);
    fit.prior_ids.push_back(fit.problem->AddResidualBlock(new ceres::NormalPrior(A, b), nullptr, p.block));
    if (IsHeld(p.block, x, o)) fit.problem->SetParameterBlockConstant(p.block);
  }
}

// Robust spread (1.4826 MAD) of each residual component, in physical units:
// the residuals are whitened by `sig`.
Eigen::Vector3d ResidualSpread(ceres::Problem& problem, const std::vector<ceres::ResidualBlockId>& ids,
                               const Eigen::Vector3d& sig) {
  std::vector<std::vector<double>> e(3);
  for (auto id : ids) {
    double r[3];
    problem.EvaluateResidualBlock(id, false, nullptr, r, nullptr);
    for (int c = 0; c < 3; ++c) e[c].push_back(r[c] * sig[c]);
  }
  Eigen::Vector3d out;
  for (int c = 0; c < 3; ++c) out[c] = std::max(Summarise(e[c]).robust_sigma, 1e-12);
  return out;
}

// Solves in passes, the sigmas re-estimated from the residuals between passes:
// at least three (sigmas from the data, then Huber), more while the motor
// lag's linearisation point moves (the windows are relinearised there).
Fit SolveInPasses(IdentificationWindows& w, const HeldCommands& cmd, const io::FlightLog& log, double smooth_s,
                  const std::vector<Prior>& priors, Params& x, const VehicleIdOptions& o) {
  constexpr int kMinPasses = 3;
  const double l = *log.meta.arm_length_m;
  Fit fit;
  double tau0 = 0.0;
  for (int pass = 0;; ++pass) {
    BuildProblem(w, l, priors, x, pass != 0, o, fit);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = o.max_iterations;
    so.num_threads = o.num_threads;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-12;
    so.parameter_tolerance = 1e-12;
    ceres::Solve(so, fit.problem.get(), &fit.summary);
    if (!fit.summary.IsSolutionUsable()) throw std::runtime_error("vehicle identification: " + fit.summary.message);
    // Below kMotorLagStepS the first-order form is exact to well under its sigma.
    const double tau_new =
        o.estimate_motor_time_constant && x.tau[0] > kMotorLagStepS ? std::min(x.tau[0], kMaxMotorLagS) : 0.0;
    const bool relinearise = std::abs(tau_new - tau0) > kMotorLagStepS;
    if (pass + 1 >= kVehicleIdMaxPasses) fit.tau_converged = !relinearise;
    if (pass + 1 >= kVehicleIdMaxPasses || (pass + 1 >= kMinPasses && !relinearise)) break;
    if (relinearise) {
      tau0 = tau_new;
      LineariseCommands(cmd, *log.motors, smooth_s, tau0, w);
    }
    fit.sig_f = ResidualSpread(*fit.problem, fit.force_ids, fit.sig_f);
    fit.sig_m = ResidualSpread(*fit.problem, fit.moment_ids, fit.sig_m);
  }
  return fit;
}

// The covariance of the free blocks, windows weighted by their residuals'
// autocorrelation.
JacobianCovariance WindowCovariance(const Fit& fit, const std::vector<Prior>& priors, const Params& x,
                                    const VehicleIdOptions& o) {
  std::vector<double*> blocks;
  for (const auto& p : priors) {
    if (!IsHeld(p.block, x, o)) blocks.push_back(p.block);
  }
  std::vector<ResidualGroup> groups;
  for (int kind = 0; kind < 2; ++kind) {
    const auto& ids = kind == 0 ? fit.force_ids : fit.moment_ids;
    double tau_max = 1.0;
    for (int c = 0; c < 3; ++c) {
      std::vector<double> e;
      for (auto id : ids) {
        double r[3];
        fit.problem->EvaluateResidualBlock(id, false, nullptr, r, nullptr);
        e.push_back(r[c]);
      }
      tau_max = std::max(tau_max, IntegratedAutocorrelationTime(e));
    }
    groups.push_back({ids, 1.0 / tau_max});
  }
  groups.push_back({fit.prior_ids, 1.0});
  return ComputeJacobianCovariance(*fit.problem, blocks, groups);
}

// The drag's regressor is a velocity differentiated from noisy positions
// (errors in variables, which the least-squares sigma ignores): the share of
// the velocity variance that is noise, lambda = sigma_v^2 / var(v), dilutes
// the estimate by that fraction of a value the prior bounds. In hover
// lambda ~ 1 and the drag sigma returns to the prior's.
void AddVelocityNoiseDilution(const std::vector<ForceWindow>& fw, const std::vector<io::TruthPose>& truth, double h,
                              const Params& x, const VehicleIdOptions& o, JacobianCovariance& cov) {
  const Eigen::Vector3d sigma_v = PositionNoiseSigma(truth) * std::sqrt(2.0) / (2.0 * h);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
  for (const auto& f : fw) mean += f.v_mean / static_cast<double>(fw.size());
  for (const auto& f : fw) sq += (f.v_mean - mean).cwiseAbs2() / static_cast<double>(fw.size());
  for (int c = 0; c < 3; ++c) {
    // A window mean of n samples of a +-h difference averages the noise over ~ (window + 2h) / (2h) lengths.
    const double noise_var = sigma_v[c] * sigma_v[c] * std::min(1.0, 2.0 * h / (o.window_s + 2.0 * h));
    const double velocity_noise_share = std::min(1.0, noise_var / std::max(sq[c], 1e-300));
    if (cov.ok && !IsHeld(x.d, x, o)) {
      const int k = cov.offset.at(x.d) + c;
      const double extra = velocity_noise_share * o.drag_prior_sigma_per_s;
      cov.C(k, k) += extra * extra;
    }
  }
}

MassAndGain MassAndGainOf(double aT, const VehicleIdOptions& o) {
  MassAndGain mg;
  mg.mass_known = o.known_mass_kg > 0.0;
  mg.c = mg.mass_known ? aT * o.known_mass_kg : 1.0;
  mg.mass = mg.mass_known ? o.known_mass_kg : 1.0 / aT;
  return mg;
}

// Every physical parameter with its sigma, prior and status (posterior / prior
// sigma), propagated from the raw blocks through the mass and the thrust gain.
std::vector<IdentifiedParameter> ParameterTable(const Params& x, const JacobianCovariance& cov, const PriorModel& pm,
                                                const VehicleIdOptions& o) {
  // Joint covariance of two scalar entries (0 for held blocks).
  const auto C = [&](const double* b1, int k1, const double* b2, int k2) {
    const auto i1 = cov.offset.find(b1), i2 = cov.offset.find(b2);
    if (i1 == cov.offset.end() || i2 == cov.offset.end()) return 0.0;
    return cov.C(i1->second + k1, i2->second + k2);
  };
  const auto prior_sigma = [&](const double* b, int k) {
    for (const auto& p : pm.priors) {
      if (p.block == b) return p.sigma[k];
    }
    return 0.0;
  };
  std::vector<IdentifiedParameter> out;
  const auto add = [&](const std::string& name, double est, double sigma, double prior, double psig, const double* b,
                       int k) {
    IdentifiedParameter p{name, est, sigma, prior, psig, ""};
    p.status = IsHeld(b, x, o) ? "held" : Status(std::sqrt(C(b, k, b, k)) / prior_sigma(b, k), o);
    out.push_back(p);
  };
  const double aT = x.a_T[0], a_T0 = pm.a_T0;
  const MassAndGain mg = MassAndGainOf(aT, o);
  const bool mass_known = mg.mass_known;
  const double c = mg.c, mass = mg.mass;
  const double s_aT = std::sqrt(C(x.a_T, 0, x.a_T, 0));
  const double ps_aT = prior_sigma(x.a_T, 0);
  add("thrust_gain_per_kg", aT, s_aT, a_T0, ps_aT, x.a_T, 0);
  if (mass_known) {
    add("thrust_gain", c, o.known_mass_kg * s_aT, a_T0 * o.known_mass_kg, o.known_mass_kg * ps_aT, x.a_T, 0);
  } else {
    add("mass_kg", mass, s_aT / (aT * aT), 1.0 / a_T0, ps_aT / (a_T0 * a_T0), x.a_T, 0);
  }
  const char* axes = "xyz";
  const std::string drag_name = o.drag_in_body_frame ? "rotor_drag_" : "drag_";
  for (int i = 0; i < 3; ++i) {
    // K_i = d_i m; with m = 1 / a_T: dK/dd = m, dK/da_T = -d m^2 (or 0 for a known mass).
    const double gd = mass, ga = mass_known ? 0.0 : -x.d[i] * mass * mass;
    const double var =
        gd * gd * C(x.d, i, x.d, i) + ga * ga * C(x.a_T, 0, x.a_T, 0) + 2 * gd * ga * C(x.d, i, x.a_T, 0);
    add(drag_name + axes[i] + "_Ns_per_m", x.d[i] * mass, std::sqrt(var), 0.0, mass * prior_sigma(x.d, i), x.d, i);
  }
  // J = c J~ (J~ in the units of the commands); dJ/dJ~ = c, dJ/da_T = m_known J~.
  const auto inertia = [&](const std::string& name, const double* b, int k, double prior) {
    const double gj = c, ga = mass_known ? o.known_mass_kg * b[k] : 0.0;
    const double var = gj * gj * C(b, k, b, k) + ga * ga * C(x.a_T, 0, x.a_T, 0) + 2 * gj * ga * C(b, k, x.a_T, 0);
    add(name, c * b[k], std::sqrt(var), c * prior, c * prior_sigma(b, k), b, k);
  };
  inertia("inertia_xx_kgm2", x.j_diag, 0, pm.J0[0]);
  inertia("inertia_yy_kgm2", x.j_diag, 1, pm.J0[1]);
  inertia("inertia_zz_kgm2", x.j_diag, 2, pm.J0[2]);
  inertia("inertia_xy_kgm2", x.j_prod, 0, 0.0);
  inertia("inertia_xz_kgm2", x.j_prod, 1, 0.0);
  inertia("inertia_yz_kgm2", x.j_prod, 2, 0.0);
  add("yaw_moment_per_thrust_m", x.k_q[0], std::sqrt(C(x.k_q, 0, x.k_q, 0)), pm.k_q0, prior_sigma(x.k_q, 0), x.k_q, 0);
  add("com_x_m", x.com[0], std::sqrt(C(x.com, 0, x.com, 0)), 0.0, prior_sigma(x.com, 0), x.com, 0);
  add("com_y_m", x.com[1], std::sqrt(C(x.com, 1, x.com, 1)), 0.0, prior_sigma(x.com, 1), x.com, 1);
  add("motor_time_constant_s", x.tau[0], std::sqrt(C(x.tau, 0, x.tau, 0)), 0.0, prior_sigma(x.tau, 0), x.tau, 0);
  for (int i = 0; i < 3; ++i) {
    add(std::string("accel_bias_") + axes[i] + "_mps2", x.b_a[i], std::sqrt(C(x.b_a, i, x.b_a, i)), 0.0,
        prior_sigma(x.b_a, i), x.b_a, i);
  }
  for (int i = 0; i < 3; ++i) {
    add(std::string("gyro_bias_") + axes[i] + "_radps", x.b_g[i], std::sqrt(C(x.b_g, i, x.b_g, i)), 0.0,
        prior_sigma(x.b_g, i), x.b_g, i);
  }
  return out;
}

// The vehicle in the simulator's schema, and the warnings about it.
void FillVehicle(const Params& x, const io::FlightLog& log, const VehicleIdOptions& o, VehicleIdentification& out) {
  const MassAndGain mg = MassAndGainOf(x.a_T[0], o);
  const double c = mg.c, mass = mg.mass;
  const char* axes = "xyz";
  const std::string drag_name = o.drag_in_body_frame ? "rotor_drag_" : "drag_";
  VehicleParams& v = out.vehicle;
  v.name = "identified";
  v.mass_kg = mass;
  v.arm_length_m = *log.meta.arm_length_m;
  v.inertia_B_kgm2 << x.j_diag[0], x.j_prod[0], x.j_prod[1], x.j_prod[0], x.j_diag[1], x.j_prod[2], x.j_prod[1],
      x.j_prod[2], x.j_diag[2];
  v.inertia_B_kgm2 *= c;
  Vec3d& drag = o.drag_in_body_frame ? v.rotor_drag_B_Ns_per_m : v.drag_Ns_per_m;
  for (int i = 0; i < 3; ++i) {
    drag[i] = x.d[i] * mass;
    if (drag[i] < 0.0) {
      out.warnings.push_back(drag_name + axes[i] + " came out negative (" + FormatSignificant(drag[i]) +
                             " N s/m); written as 0");
      drag[i] = 0.0;
    }
  }
  v.yaw_moment_per_thrust_m = x.k_q[0];
  v.gravity_mps2 = log.meta.gravity_mps2;
  // The lag goes into the vehicle only when the flight resolved it; a guess
  // at the prior would put a lag the data never showed into every tuning run.
  const IdentifiedParameter* tau_p = out.Find("motor_time_constant_s");
  out.motor_time_constant_resolved = tau_p->status == "excited";
  if (out.motor_time_constant_resolved && x.tau[0] > 3.0 * tau_p->sigma) {
    v.motor_dynamics.time_constant_s = x.tau[0];
  } else if (!out.motor_time_constant_resolved && tau_p->status != "held") {
    out.warnings.push_back("the motor time constant is not resolved by this flight (" +
                           FormatSignificant(x.tau[0] * 1e3, 3) + " +- " + FormatSignificant(tau_p->sigma * 1e3, 3) +
                           " ms, " + tau_p->status +
                           "): the vehicle file has no motor lag; fly fast thrust changes to identify it");
  }
  const std::string problem_text = ValidateVehicle(v);
  if (!problem_text.empty()) out.warnings.push_back("the identified vehicle is not physical: " + problem_text);
}

std::string ReportMarkdown(const VehicleIdentification& out, const std::string& dir, const WindowSampling& s,
                           const Fit& fit, const VehicleIdOptions& o) {
  const bool mass_known = o.known_mass_kg > 0.0;
  const Eigen::Vector3d& sig_f = fit.sig_f;
  const Eigen::Vector3d& sig_m = fit.sig_m;
  std::ostringstream r;
  r << "# Vehicle identification\n\n"
    << "Log: `" << dir << "`; " << out.windows << " windows of " << s.n << " IMU samples ("
    << FormatSignificant(s.n * s.dt_imu_s) << " s), " << out.windows_dropped << " dropped (pose gap or no command); "
    << fit.summary.iterations.size() << " solver iterations, final cost " << FormatSignificant(fit.summary.final_cost)
    << ".\n\n"
    << (mass_known
            ? "Mass given (" + FormatSignificant(o.known_mass_kg) + " kg): the commands' thrust gain is estimated.\n\n"
            : "Motor commands taken as true thrusts (gain 1): the mass is 1 / thrust_gain_per_kg.\n\n")
    << "Residual spread after the fit (1.4826 MAD): force " << FormatSignificant(sig_f[0], 3) << ", "
    << FormatSignificant(sig_f[1], 3) << ", " << FormatSignificant(sig_f[2], 3) << " m/s^2; angular acceleration "
    << FormatSignificant(sig_m[0], 3) << ", " << FormatSignificant(sig_m[1], 3) << ", "
    << FormatSignificant(sig_m[2], 3) << " rad/s^2.\n\n"
    << "Status: posterior sigma / prior sigma below " << o.excited_ratio << " = excited, above " << o.at_prior_ratio
    << " = at prior (the flight did not determine it), between = weak.\n\n"
    << "| parameter | estimate | sigma | prior | prior sigma | sigma / prior sigma | status |\n"
    << "|---|---|---|---|---|---|---|\n";
  for (const auto& p : out.parameters) {
    r << "| " << p.name << " | " << FormatSignificant(p.estimate, 5) << " | " << FormatSignificant(p.sigma, 3) << " | "
      << FormatSignificant(p.prior, 4) << " | " << FormatSignificant(p.prior_sigma, 3) << " | "
      << FormatSignificant(p.Ratio(), 3) << " | " << p.status << " |\n";
  }
  r << "\nThe centre-of-mass height is not identified (the rotor thrusts act along z; it would show only in an IMU "
       "lever arm) and is reported as 0.\n";
  if (!out.warnings.empty()) {
    r << "\n## Warnings\n\n";
    for (const auto& w : out.warnings) r << "- " << w << "\n";
  }
  return r.str();
}

}  // namespace

const IdentifiedParameter* VehicleIdentification::Find(const std::string& name) const {
  for (const auto& p : parameters) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

VehicleIdentification RunVehicleIdentification(const io::FlightLog& log, const VehicleIdOptions& o) {
  const std::string dir = LogFolder(log);
  CheckInputs(log, dir);
  const HeldCommands cmd(*log.motors);
  const TruthInterpolator pose(*log.truth, o.max_pose_gap_s);
  const WindowSampling s = MeasureSampling(log, cmd, o, dir);
  IdentificationWindows w = BuildWindows(log.imu, cmd, pose, s, o);
  LineariseCommands(cmd, *log.motors, s.smooth_s, 0.0, w);
  if (w.force.size() < 50) {
    throw io::InputError(dir + "/motors.csv", 0, "",
                         "motors.csv, imu.csv and truth.csv overlap in " + std::to_string(w.force.size()) +
                             " windows of " + FormatSignificant(o.window_s) + " s (at least 50 needed)");
  }
  Params x;
  const PriorModel pm =
      MakePriors(w, log.meta.gravity_mps2, *log.meta.arm_length_m, *log.meta.yaw_moment_per_thrust_m, o, x);
  const Fit fit = SolveInPasses(w, cmd, log, s.smooth_s, pm.priors, x, o);
  JacobianCovariance cov = WindowCovariance(fit, pm.priors, x, o);
  AddVelocityNoiseDilution(w.force, *log.truth, s.h_s, x, o, cov);

  VehicleIdentification out;
  out.windows = static_cast<int>(w.force.size());
  out.windows_dropped = w.dropped;
  out.force_residual_sigma_mps2 = fit.sig_f;
  out.angular_residual_sigma_radps2 = fit.sig_m;
  if (!cov.ok) out.warnings.push_back("the information matrix is rank deficient: sigmas are NaN");
  if (!fit.tau_converged) {
    out.warnings.push_back("the motor time constant's linearisation had not settled after " +
                           std::to_string(kVehicleIdMaxPasses) + " passes");
  }
  out.parameters = ParameterTable(x, cov, pm, o);
  out.motor_time_constant_s = x.tau[0];
  out.motor_time_constant_sigma_s = out.Find("motor_time_constant_s")->sigma;
  out.com_offset_B_m = Vec3d(x.com[0], x.com[1], 0.0);
  FillVehicle(x, log, o, out);
  for (const auto& p : out.parameters) {
    if (p.status == "at prior" && p.name.find("bias") == std::string::npos) {
      out.warnings.push_back(p.name + " was not excited by this flight: it stays at its prior (" +
                             FormatSignificant(p.prior) + " +- " + FormatSignificant(p.prior_sigma) + ")");
    }
  }
  out.report_markdown = ReportMarkdown(out, dir, s, fit, o);
  return out;
}

std::string VehicleIdentificationYaml(const VehicleIdentification& id) {
  const VehicleParams& v = id.vehicle;
  const auto num = [](double x) { return io::ExactNumber(x); };
  std::ostringstream y;
  y << "# Identified by `quadsmc calibrate --method vehicle` (docs/calibration.md).\n"
    << "name: " << v.name << "\n"
    << "mass_kg: " << num(v.mass_kg) << "\n"
    << "arm_length_m: " << num(v.arm_length_m) << "\n"
    << "inertia_kgm2: [";
  for (int r = 0; r < 3; ++r) {
    y << (r ? ", " : "") << "[" << num(v.inertia_B_kgm2(r, 0)) << ", " << num(v.inertia_B_kgm2(r, 1)) << ", "
      << num(v.inertia_B_kgm2(r, 2)) << "]";
  }
  y << "]\n"
    << "drag_Ns_per_m: [" << num(v.drag_Ns_per_m[0]) << ", " << num(v.drag_Ns_per_m[1]) << ", "
    << num(v.drag_Ns_per_m[2]) << "]\n";
  if (!v.rotor_drag_B_Ns_per_m.isZero(0.0)) {
    y << "rotor_drag_Ns_per_m: [" << num(v.rotor_drag_B_Ns_per_m[0]) << ", " << num(v.rotor_drag_B_Ns_per_m[1]) << ", "
      << num(v.rotor_drag_B_Ns_per_m[2]) << "]   # body frame: F = -R D R^T v\n";
  }
  y << "yaw_moment_per_thrust_m: " << num(v.yaw_moment_per_thrust_m) << "\n"
    << "gravity_mps2: " << num(v.gravity_mps2) << "\n"
    << "motors:\n  limits: false   # not identified: set the real limits by hand\n";
  if (v.motor_dynamics.time_constant_s > 0.0) {
    y << "  time_constant_s: " << num(v.motor_dynamics.time_constant_s) << "   # identified (see below)\n";
  }
  y << "identification:   # not read by the simulator\n"
    << "  com_offset_B_m: [" << num(id.com_offset_B_m[0]) << ", " << num(id.com_offset_B_m[1]) << ", 0]\n"
    << "  motor_time_constant_s: " << num(id.motor_time_constant_s) << "\n"
    << "  parameters:\n";
  for (const auto& p : id.parameters) {
    y << "    " << p.name << ": {estimate: " << num(p.estimate) << ", sigma: " << num(p.sigma)
      << ", prior_sigma: " << num(p.prior_sigma) << ", status: " << p.status << "}\n";
  }
  return y.str();
}

}  // namespace quadsmc::calibration
