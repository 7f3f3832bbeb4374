#include "apps/simulate_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <ostream>
#include <vector>

#include <CLI/CLI.hpp>

#include "quadsmc/calibration/vehicle_excitation_log.h"
#include "quadsmc/core/estimated_simulation.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/plots.h"
#include "quadsmc/io/results_io.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/sim_flight_log.h"
#include "quadsmc/io/text_file.h"

namespace quadsmc::apps {

namespace {

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

constexpr const char* kExcitation = "excitation";
constexpr const char* kExcitationHover = "excitation_hover";
// The built-in vehicle with motor limits: without them the log could hold pulling rotors.
constexpr const char* kExcitationDefaultVehicle = "quad_2kg_realistic";

calibration::ExcitationLogOptions ExcitationOptions(const SimulateOptions& o) {
  calibration::ExcitationLogOptions e;
  e.duration_s = o.excitation_duration_s;
  e.hover_only = o.scenario == kExcitationHover;
  e.seed = o.excitation_seed;
  return e;
}

}  // namespace

bool IsExcitationScenario(const std::string& scenario) {
  return (scenario == kExcitation || scenario == kExcitationHover) && !io::PathExists(scenario);
}

namespace {

// The scenario the command flies: the file or the excitation flight, with the --vehicle, --anchors and --gains
// given on the command line, checked whole.
Scenario CommandLineScenario(const SimulateOptions& o, bool excitation) {
  const VehicleParams vehicle = o.vehicle.empty() ? VehicleParams{} : io::ReadVehicle(o.vehicle);
  Scenario sc =
      excitation ? calibration::ExcitationScenario(
                       o.vehicle.empty() ? io::ReadVehicle(kExcitationDefaultVehicle) : vehicle, ExcitationOptions(o))
                 : io::ReadScenario(o.scenario);
  if (!o.vehicle.empty()) sc.vehicle = vehicle;
  if (!o.excitation_anchors.empty()) {
    if (!excitation) {
      throw io::InputError("command line", 0, "--anchors",
                           "only for the scenarios excitation and excitation_hover (a scenario file has its own)");
    }
    // The site's sensors; the IMU, estimator and seed stay the excitation's.
    const Scenario site = io::ReadScenario(o.excitation_anchors);
    sc.estimation.anchors = site.estimation.anchors;
    sc.estimation.uwb = site.estimation.uwb;
    sc.estimation.log_anchor_prior_sigma_m = site.estimation.log_anchor_prior_sigma_m;
  }
  if (!o.gains.empty()) sc.gains = io::ReadGainsFile(o.gains).gains;
  if (const std::string problem = ValidateScenario(sc); !problem.empty()) {
    throw io::InputError(o.gains.empty() ? o.scenario : o.gains, 0, problem.substr(0, problem.find(':')),
                         problem.substr(problem.find(':') + 2));
  }
  return sc;
}

// The identification flight: true state in the loop, motion-capture noise on the pose; its log is written as the
// run makes it (flight_log/ and log.csv thinned to every log_every-th step).
SimulationResult FlyExcitation(const Scenario& sc, const SimulateOptions& o, long log_every,
                               const io::StagedFolder& staged) {
  const calibration::ExcitationLogOptions eo = ExcitationOptions(o);
  io::SimulationLogWriter::Options wo;
  wo.log_csv_path = staged.File("log.csv");
  wo.log_csv_every = log_every;
  wo.flight_log_dir = staged.File("flight_log");
  wo.com_offset_B_m = eo.com_offset_B_m;
  wo.mixer.emplace(sc.vehicle.arm_length_m, sc.vehicle.yaw_moment_per_thrust_m);
  io::SimulationLogWriter writer(wo);
  SimulationResult r = calibration::StreamExcitationFlight(sc, eo, writer);
  writer.Finish(sc.estimation, sc.vehicle, sc.name, calibration::ExcitationLogNotes(sc));
  return r;
}

// Any other scenario: the log and the sensor samples are written as the run makes them, so memory does not grow
// with the duration.
SimulationResult FlyStreamed(const Scenario& sc, SimulationOptions so, bool with_sensors, long log_every,
                             const io::StagedFolder& staged, SensorRecord* record) {
  io::SimulationLogWriter::Options wo;
  wo.log_csv_path = staged.File("log.csv");
  wo.log_csv_every = with_sensors ? log_every : 1L;
  wo.flight_log_dir = with_sensors ? staged.File("flight_log") : std::string();
  io::SimulationLogWriter writer(wo);
  so.log_sink = &writer;
  record->sink = &writer;
  SimulationResult r =
      with_sensors ? SimulateEstimated(sc, so, record, sc.state == StateSource::kEstimated) : Simulate(sc, so);
  writer.Finish(sc.estimation, sc.vehicle, sc.name);
  return r;
}

void PrintTrackingTable(const Scenario& sc, const SimulationResult& r, std::ostream& out) {
  if (!sc.trajectory.attitude_only()) {
    out << "axis      MAE [m]    IAE [m s]   ISE [m2 s]  RMS 2nd half [m]\n";
    const char* axes = "xyz";
    for (int i = 0; i < 3; ++i) {
      const ErrorIndices& e = r.metrics.position[i];
      out << "  " << axes[i] << "  " << Fmt("%11.4f", e.mae) << Fmt("%12.4f", e.iae) << Fmt("%12.4f", e.ise)
          << Fmt("%14.5f", e.rms_last_half) << "\n";
    }
  }
  out << "e_R      IAE         ISE\n";
  for (int i = 0; i < 3; ++i) {
    out << "  e_R" << i + 1 << Fmt("%10.4f", r.metrics.attitude[i].iae) << Fmt("%12.4f", r.metrics.attitude[i].ise)
        << "\n";
  }
  out << "ISCI     u1 " << Fmt("%.4g", r.metrics.inputs[0].isci) << "  u2 " << Fmt("%.4g", r.metrics.inputs[1].isci)
      << "  u3 " << Fmt("%.4g", r.metrics.inputs[2].isci) << "  u4 " << Fmt("%.4g", r.metrics.inputs[3].isci) << "\n";
  out << "max tilt " << Fmt("%.1f", r.metrics.max_tilt_rad * 180.0 / M_PI) << " deg, motor saturation "
      << Fmt("%.1f", 100.0 * r.metrics.motor_saturation_share) << " % of steps\n";
}

void PrintStateSource(const Scenario& sc, const SimulationResult& r, const SensorRecord& record, bool excitation,
                      std::ostream& out) {
  if (excitation) {
    out << "state: true (the excitation flight records its sensors; pose noise on truth.csv)\n";
  } else if (sc.state == StateSource::kEstimated) {
    out << "state: estimated (" << record.ekf_updates_accepted << " EKF updates accepted, "
        << record.ekf_updates_rejected << " gated, " << record.multilateration_failures
        << " multilateration failures)\n";
  }
  if (r.estimation && !excitation) {
    const EstimatorDiagnostics& d = *r.estimation;
    out << "estimate error RMS: position " << Fmt("%.3f", d.PositionErrorRms()) << " m, velocity "
        << Fmt("%.3f", d.VelocityErrorRmsPerAxis()) << " m/s per axis (EKF sigma " << Fmt("%.3f", d.MeanVelocitySigma())
        << "), attitude " << Fmt("%.4f", d.AttitudeErrorRms()) << " rad; gyro clipped on "
        << Fmt("%.2f", 100.0 * d.GyroClippedShare()) << " % of samples, accelerometer on "
        << Fmt("%.2f", 100.0 * d.AccelClippedShare()) << " %\n";
  }
}

}  // namespace

int RunSimulate(const SimulateOptions& o, std::ostream& out) {
  const bool excitation = IsExcitationScenario(o.scenario);
  if (o.excitation_options_given && !excitation) {
    throw io::InputError("command line", 0, "--duration-s/--seed",
                         "only for the scenarios excitation and excitation_hover (a scenario file sets its duration)");
  }
  const Scenario sc = CommandLineScenario(o, excitation);
  SimulationOptions so;
  so.record_log = true;
  so.log_rate_hz = o.log_rate_hz;
  // A flight log also carries every motor command (motors.csv): record each
  // control step and thin the rows for log.csv to the rate asked for (the
  // loop keeps every (inner / log rate)-th step, so the thinned rows are the
  // same rows).
  const long log_every = std::max(1L, std::lround(sc.rates.inner_hz / o.log_rate_hz));
  // Estimated-state scenarios, --flight-log and the excitation flights also
  // simulate the sensors and write them as DIR/flight_log/ (docs/calibration.md).
  const bool with_sensors = sc.state == StateSource::kEstimated || o.flight_log || excitation;
  if (with_sensors) so.log_rate_hz = sc.rates.inner_hz;
  namespace fs = std::filesystem;
  // Everything is written into a staging folder beside --out and renamed into
  // place at the end: the folder is complete or absent, also after a kill.
  io::StagedFolder staged(o.out_dir);
  SensorRecord record;
  const SimulationResult r = excitation ? FlyExcitation(sc, o, log_every, staged)
                                        : FlyStreamed(sc, so, with_sensors, log_every, staged, &record);
  const nlohmann::json metrics = io::MetricsToJson(r);
  io::WriteFileAtomic(staged.File("metrics.json"), metrics.dump(2) + "\n");
  std::string plot_note;
  if (o.plots)
    plot_note = io::WriteSimulationPlots(staged.path().string(), sc.name + " (" + io::ControllerName(sc.gains) + ")",
                                         sc.trajectory.attitude_only());
  staged.Commit();
  if (!plot_note.empty()) std::cerr << "warning: " << plot_note << "\n";

  if (o.json) {
    out << metrics.dump(2) << "\n";
    return kExitSuccess;
  }
  out << "scenario " << sc.name << ", controller " << io::ControllerName(sc.gains) << ", " << sc.duration_s << " s: "
      << (r.diverged ? "DIVERGED at " + Fmt("%.3f", r.diverged_at_s) + " s (" + r.divergence_reason + ")" : "completed")
      << "\n";
  PrintTrackingTable(sc, r, out);
  PrintStateSource(sc, r, record, excitation, out);
  out << "wrote " << (fs::path(o.out_dir) / "metrics.json").string() << ", log.csv"
      << (o.plots && plot_note.empty() ? ", plots (*.png)" : "") << (with_sensors ? ", flight_log/" : "") << "\n";
  return kExitSuccess;
}

Command AddSimulateCommand(CLI::App& app) {
  auto opts = std::make_shared<SimulateOptions>();
  CLI::App* cmd =
      app.add_subcommand("simulate", "Simulate one closed-loop scenario; writes metrics.json, log.csv, plots");
  cmd->add_option("--scenario", opts->scenario,
                  "Scenario YAML file or built-in name (helix, circle, rectangle, ...; excitation and "
                  "excitation_hover: the vehicle-identification flights, which always write DIR/flight_log/)")
      ->required();
  cmd->add_option("--vehicle", opts->vehicle, "Vehicle YAML file or built-in name replacing the scenario's vehicle");
  CLI::Option* duration =
      cmd->add_option("--duration-s", opts->excitation_duration_s, "excitation scenarios: flight duration [s]")
          ->check(CLI::Range(5.0, 3600.0));
  CLI::Option* seed =
      cmd->add_option("--seed", opts->excitation_seed, "excitation scenarios: seed of the sensor and pose noise");
  cmd->add_option("--anchors", opts->excitation_anchors,
                  "excitation scenarios: scenario YAML whose estimation section gives the UWB site (anchors, "
                  "range biases, UWB model) for flight_log/uwb.csv; default the paper's floor rectangle");
  cmd->add_option("--gains", opts->gains, "Gains YAML (e.g. written by tune); overrides the scenario's gains");
  cmd->add_option("--out", opts->out_dir, "Output folder (replaced whole, atomically)")->required();
  cmd->add_option("--log-rate-hz", opts->log_rate_hz, "Rate of log.csv rows [Hz]")->check(CLI::PositiveNumber);
  cmd->add_flag("!--no-plots", opts->plots, "Do not run gnuplot");
  cmd->add_flag("--flight-log", opts->flight_log,
                "Also simulate the sensors (the scenario's estimation: or the defaults) and write DIR/flight_log/");
  cmd->add_flag("--json", opts->json, "Print metrics.json to stdout instead of the summary table");
  return Command{cmd, [opts, duration, seed]() {
                   opts->excitation_options_given = duration->count() > 0 || seed->count() > 0;
                   return RunSimulate(*opts, std::cout);
                 }};
}

}  // namespace quadsmc::apps
