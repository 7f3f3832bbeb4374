#include "quadsmc/core/estimated_simulation.h"

#include <cmath>
#include <stdexcept>

#include "quadsmc/core/closed_loop.h"

namespace quadsmc {

SimulationResult SimulateEstimated(const Scenario& sc, const SimulationOptions& options, SensorRecord* record,
                                   bool feed_estimate) {
  const std::string problem = ValidateScenario(sc);
  if (!problem.empty()) throw std::invalid_argument(problem);
  // A perfect-state flight that only records sensors runs them at the loop's
  // rates (the IMU sampled every inner step, the UWB every outer step).
  Scenario run = sc;
  run.estimation.imu.rate_hz = sc.rates.inner_hz;
  run.estimation.uwb.rate_hz = sc.rates.outer_hz;
  if (feed_estimate) run.state = StateSource::kEstimated;
  const std::string est_problem = ValidateScenario(run);
  if (!est_problem.empty()) throw std::invalid_argument(est_problem);
  if (feed_estimate && (sc.estimation.imu.rate_hz != run.estimation.imu.rate_hz ||
                        sc.estimation.uwb.rate_hz != run.estimation.uwb.rate_hz)) {
    throw std::invalid_argument("estimation: the IMU rate must equal rates.inner_hz and the UWB rate rates.outer_hz");
  }
  if (record != nullptr) {
    *record = SensorRecord{};
    record->Reserve(sc.duration_s, sc.rates.inner_hz, sc.rates.outer_hz,
                    static_cast<int>(sc.estimation.anchors.size()));
  }
  const NominalModel model = NominalModelOf(sc.vehicle);
  const CascadeSettings settings = CascadeSettingsOf(sc);
  const double g = sc.vehicle.gravity_mps2;
  EstimatorDiagnostics diag;
  // Whole periods: ValidateScenario checked that the latencies are multiples of 1 / inner_hz.
  const SensorLatencyPeriods latency{
      static_cast<int>(std::lround(sc.vehicle.sensor_latency.imu_s * sc.rates.inner_hz)),
      static_cast<int>(std::lround(sc.vehicle.sensor_latency.uwb_s * sc.rates.inner_hz))};
  SimulationResult result;
  if (const auto* smc = std::get_if<SmcGains>(&sc.gains)) {
    const CascadeController inner(SmcController(*smc, model), settings);
    result = SimulateClosedLoop(
        run, EstimatedStateController(inner, run.estimation, g, feed_estimate, record, &diag, latency), options);
  } else if (const auto* pid = std::get_if<PidGains>(&sc.gains)) {
    const CascadeController inner(PidController(*pid, model), settings);
    result = SimulateClosedLoop(
        run, EstimatedStateController(inner, run.estimation, g, feed_estimate, record, &diag, latency), options);
  } else {
    const CascadeController inner(PdController(std::get<PdGains>(sc.gains), model), settings);
    result = SimulateClosedLoop(
        run, EstimatedStateController(inner, run.estimation, g, feed_estimate, record, &diag, latency), options);
  }
  result.estimation = diag;
  return result;
}

}  // namespace quadsmc
