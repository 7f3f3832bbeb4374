// The exported C controller flies the tuner's held-out scenarios.
// A small real tune writes gains.yaml (with its held-out scenarios inline);
// export reads that file as it is and flies exactly those scenarios.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "quadsmc/firmware/exporter.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/tuning/report.h"
#include "quadsmc/tuning/tuner.h"
#include "quadsmc/tuning/tuning_config.h"
#include "tests/common/temp_root.h"

namespace quadsmc::firmware {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  return test::FreshTempDir("held_out/" + name);  // removed when the test program ends
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
  return p.string();
}

// Training: a 5 s circle. Held out: a 6 s helix x {nominal, payload} x {nominal
// vehicle, one Monte-Carlo sample whose mass, inertia and drag differ}. A short
// local search: the point is the file it writes, not the gains.
const char* kTuning = R"(schema: quadsmc.tuning/1
start_gains: paper_smc
parameters:
  - {gain: outer.k, axes: all, lower: 0.3, upper: 5}
  - {gain: outer.eta, axes: all, lower: 0.5, upper: 20}
training:
  trajectories: [{scenario: circle, duration_s: 5}]
validation:
  trajectories: [{scenario: helix, duration_s: 6}]
  cases:
    - {name: nominal}
    - name: payload
      disturbances:
        - {type: mass_step, t_s: 2, delta_kg: 0.3}
        - {type: gust_W, sigma_N: [0.2, 0.2, 0.1], correlation_time_s: 0.5, seed: 11}
  monte_carlo: {samples: 1, include_nominal: true, seed: 3, mass_pct: 10, inertia_pct: 10, drag_pct: 20}
  limits: {max_position_rms_last_half_m: 0.2, max_attitude_rms_last_half: 0.1, max_tilt_deg: 50}
constraints: {max_tilt_deg: 45}
search:
  seed: 2
  stages: [{algorithm: LN_SBPLX, max_evaluations: 12}]
report: {sensitivity: false, plots: false}
)";

// One real tuning run shared by the tests of this file (about a second).
const tuning::TuningOutcome& Tuned() {
  static const tuning::TuningOutcome o = [] {
    tuning::TuningRunOptions opt;
    opt.threads = 1;
    return tuning::RunTuning(tuning::ParseTuningConfig(kTuning, "tune.yaml", ""), opt);
  }();
  return o;
}

std::string TunedGainsFile(const fs::path& dir) {
  tuning::WriteTuningOutputs(Tuned(), dir.string());
  return (dir / "gains.yaml").string();
}

TEST(ExportHeldOut, FliesExactlyTheTunersHeldOutScenariosFromTheGainsFileAsWritten) {
  // GIVEN a gains file written by a real tune
  const fs::path d = TempDir("tuned");
  const tuning::TuningOutcome& t = Tuned();
  ASSERT_EQ(t.validation_names.size(), 4u);  // helix x {nominal, payload} x {nominal, mc0}
  ExportOptions o;
  o.gains = TunedGainsFile(d);
  o.out_dir = (d / "out").string();
  // WHEN exported
  const ExportResult r = RunExport(o);
  // THEN the SIL report names exactly the held-out scenarios, in order
  EXPECT_EQ(r.report.scenario_sources, t.validation_names);
  ASSERT_EQ(r.report.scenarios.size(), t.validation_names.size());
  for (std::size_t i = 0; i < r.report.scenarios.size(); ++i) {
    EXPECT_EQ(r.report.scenarios[i].scenario, t.validation_names[i]);
  }
  EXPECT_TRUE(r.report.passed()) << r.report.Summary();
  // The tuner's limits are the ones checked (50 deg, not export's default 60 deg).
  EXPECT_DOUBLE_EQ(r.report.limits.max_tilt_rad, 50.0 * M_PI / 180.0);
  EXPECT_DOUBLE_EQ(r.report.limits.max_position_rms_last_half_m, 0.2);
  // The exported controller is the nominal vehicle (validation.vehicle): the
  // Monte-Carlo sample's drag is a plant deviation the firmware does not know.
  EXPECT_NE(r.report.vehicle_source.find("validation.vehicle"), std::string::npos) << r.report.vehicle_source;
  const nlohmann::json man = nlohmann::json::parse(Read(d / "out" / "quadsmc_manifest.json"));
  for (const auto& v : man["values"]) {
    if (v["name"] == "controller.vehicle.drag_Ns_per_m") {
      EXPECT_EQ(v["value"][0].get<double>(),
                static_cast<double>(static_cast<float>(t.config.validation.vehicle.drag_Ns_per_m[0] +
                                                       t.config.validation.vehicle.rotor_drag_B_Ns_per_m[0])));
    }
  }
  // On a nominal-vehicle scenario the C controller tracks what the tuner's C++
  // run of the tuned gains measured: the late position RMS agrees to 1e-5 m
  // (the SIL position deviation is below 1e-6 m on these runs: the report's column).
  for (std::size_t i : {std::size_t{0}, std::size_t{2}}) {
    ASSERT_EQ(t.validation_names[i].find("/mc"), std::string::npos);
    const RunMetrics& m = t.smc.valid_tuned->runs[i].metrics;
    EXPECT_LT(r.report.scenarios[i].sil.max_position_m, 1e-6) << t.validation_names[i];
    EXPECT_NEAR(r.report.scenarios[i].position_rms_last_half_m, io::PositionRmsLastHalf(m), 1e-5)
        << t.validation_names[i];
  }
}

TEST(ExportHeldOut, ABadInlineScenarioFailsWithFileLineAndFieldAndWritesNothing) {
  const fs::path d = TempDir("bad");
  const std::string text = Read(TunedGainsFile(d));
  // GIVEN the tuner's file with the first held-out scenario's helix radius made negative
  const std::size_t scen = text.find("  scenarios:\n");
  ASSERT_NE(scen, std::string::npos);
  const std::size_t at = text.find("radius_m: ", scen);
  ASSERT_NE(at, std::string::npos);
  const std::size_t eol = text.find('\n', at);
  std::string bad = text.substr(0, at) + "radius_m: -1" + text.substr(eol);
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
  ExportOptions o;
  o.gains = Write(d / "gains_bad.yaml", bad);
  o.out_dir = (d / "out").string();
  try {
    RunExport(o);
    ADD_FAILURE() << "accepted a negative radius";
  } catch (const io::InputError& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.find('\n'), std::string::npos) << w;
    EXPECT_EQ(e.file(), o.gains) << w;
    EXPECT_EQ(e.line(), line) << w;
    EXPECT_EQ(e.field(), "validation.scenarios[0].scenario.trajectory.radius_m") << w;
    EXPECT_NE(w.find("must be > 0"), std::string::npos) << w;
  }
  EXPECT_FALSE(fs::exists(d / "out"));
  // An unknown key inside an inline scenario is an error too, with its own line.
  const std::size_t dur = text.find("duration_s: ", scen);
  ASSERT_NE(dur, std::string::npos);
  bad = text.substr(0, dur) + "duraton_s: " + text.substr(dur + std::string("duration_s: ").size());
  o.gains = Write(d / "gains_typo.yaml", bad);
  try {
    RunExport(o);
    ADD_FAILURE() << "accepted a typo";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.field(), "validation.scenarios[0].scenario.duraton_s") << e.what();
    EXPECT_EQ(e.line(), 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(dur), '\n')));
  }
  EXPECT_FALSE(fs::exists(d / "out"));
}

TEST(ExportHeldOut, WithoutValidationScenariosTheDefaultsAreFlown) {
  const fs::path d = TempDir("default");
  ExportOptions o;
  o.gains = "paper_smc";
  o.out_dir = (d / "out").string();
  const ExportResult r = RunExport(o);
  EXPECT_EQ(r.report.scenario_sources, DefaultValidationScenarios());
  EXPECT_TRUE(r.report.passed()) << r.report.Summary();
  EXPECT_NE(r.report.vehicle_source.find("validation scenarios' vehicle"), std::string::npos);
}

TEST(ExportHeldOut, AnEstimatedStateScenarioIsFlownByTheCControllerOnEstimatedState) {
  // GIVEN a gains file whose validation list holds Section 5's experiment (estimated state)
  const fs::path d = TempDir("estimated");
  ExportOptions o;
  o.gains = Write(d / "g.yaml", R"(schema: quadsmc.gains/1
controller: smc
outer: {c: 1, k: 1.29, eta: 4.79, phi: 0.1}
inner: {beta: 10, lambda: 5, gamma: 0.1, phi: 0.1, epsilon: 0.5}
validation:
  scenarios: [helix, experiment_helix_smc]
  limits: {max_position_rms_last_half_m: 0.3}
)");
  o.out_dir = (d / "out").string();
  const ExportResult r = RunExport(o);
  ASSERT_EQ(r.report.scenarios.size(), 2u);
  EXPECT_TRUE(r.report.passed()) << r.report.Summary();
  const ScenarioVerdict& truth = r.report.scenarios[0];
  const ScenarioVerdict& est = r.report.scenarios[1];
  // The estimator's errors reach the loop: on true state the helix's late RMS
  // is ~1e-4 m, behind UWB + IMU estimation it is ~0.14 m (docs/estimation.md).
  EXPECT_LT(truth.position_rms_last_half_m, 1e-3);
  EXPECT_GT(est.position_rms_last_half_m, 0.05);
  // The C and C++ controllers see the same estimator (same seeds), so they
  // agree within the float32-derived tolerance even on the noisy estimate.
  EXPECT_LE(est.sil.max_position_m, est.tolerance_position_m);
  EXPECT_GT(est.sil.max_position_m, 0.0);
  // The header's estimator section comes from that scenario's estimation spec.
  const std::string h = r.files.at("quadsmc_config.h");
  EXPECT_NE(h.find("validation scenario 'experiment_helix_smc'"), std::string::npos);
  EXPECT_NE(h.find("from experiment_helix_smc:"), std::string::npos);
  EXPECT_NE(h.find("estimation.sensors.uwb.noise_variance_m2"), std::string::npos);
}

}  // namespace
}  // namespace quadsmc::firmware
