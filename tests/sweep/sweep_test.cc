// quadsmc sweep: determinism across threads and sample counts, exact replay of
// the worst samples, statistics against closed forms, strict config errors.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apps/sweep_command.h"
#include "quadsmc/core/batch/batch_simulator.h"
#include "quadsmc/core/estimation/random.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/scenario_writer.h"
#include "quadsmc/sweep/sampler.h"
#include "quadsmc/sweep/statistics.h"
#include "quadsmc/sweep/sweep.h"
#include "tests/common/temp_root.h"

namespace quadsmc::sweep {
namespace {

namespace fs = std::filesystem;

const std::string kData = std::string(QUADSMC_SOURCE_DIR) + "/tests/sweep/data/";

std::string ReadAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string l; std::getline(s, l);) out.push_back(l);
  return out;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string f; std::getline(s, f, ',');) out.push_back(f);
  return out;
}

fs::path TempDir(const std::string& name) {
  const fs::path p = test::TempRoot() / ("sweep_" + name);  // removed when the test program ends
  fs::remove_all(p);
  fs::create_directories(test::TempRoot());
  return p;
}

SweepOptions Options(const fs::path& out, int threads) {
  SweepOptions o;
  o.out_dir = out.string();
  o.threads = threads;
  o.plots = false;
  o.progress = false;
  o.worst = 3;
  return o;
}

TEST(SweepTest, OneAndTwoThreadsWriteTheSameBytes) {
  const SweepConfig c = ReadSweepConfig(kData + "mixed.yaml");
  const fs::path a = TempDir("t1"), b = TempDir("t2");
  RunSweep(c, Options(a, 1));
  RunSweep(c, Options(b, 2));
  for (const char* f : {"samples.csv", "summary.json", "report.md"}) {
    EXPECT_EQ(ReadAll(a / f), ReadAll(b / f)) << f;
  }
  EXPECT_EQ(Lines(ReadAll(a / "samples.csv")).size(), 13u);  // header + 12 samples
  // Nothing of the staging folder is left beside the output once it is in place.
  for (const auto& e : fs::directory_iterator(a.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find("." + a.filename().string() + ".staging"), std::string::npos)
        << e.path();
  }
}

// A sample's path (batch lane or scalar run) is decided by the sample alone, and
// its result depends on nothing else: not the thread count, the sample count,
// nor which samples share its chunk or its batch.
TEST(SweepTest, BatchAndScalarSamplesDoNotDependOnTheirNeighbours) {
  const SweepConfig c = ReadSweepConfig(kData + "mixed_paths.yaml");
  const fs::path a = TempDir("paths1"), b = TempDir("paths2"), p = TempDir("paths_prefix");
  RunSweep(c, Options(a, 1));
  RunSweep(c, Options(b, 2));
  SweepOptions op = Options(p, 2);
  op.samples = 7;
  RunSweep(c, op);
  for (const char* f : {"samples.csv", "summary.json", "report.md"}) EXPECT_EQ(ReadAll(a / f), ReadAll(b / f)) << f;
  const std::vector<std::string> la = Lines(ReadAll(a / "samples.csv")), lp = Lines(ReadAll(p / "samples.csv"));
  ASSERT_EQ(la.size(), 22u);
  ASSERT_EQ(lp.size(), 8u);
  for (std::size_t i = 0; i < lp.size(); ++i) EXPECT_EQ(lp[i], la[i]);
  // Each row is the sample flown alone: a batch of one lane, or Simulate().
  const std::vector<std::string> header = Split(la[0]);
  const auto first_metric = std::find(header.begin(), header.end(), MetricNames()[0]) - header.begin();
  int batched = 0, scalar = 0;
  for (long i = 0; i < 21; ++i) {
    const Scenario s = SampleScenario(c, i);
    const bool lane = FliesInBatch(s, Engine::kBatch);
    (lane ? batched : scalar) += 1;
    const SimulationResult r = lane ? SimulateBatch(std::span<const Scenario>(&s, 1))[0] : Simulate(s);
    const SampleOutcome o = Assess(i, r, c.limits);
    const std::vector<std::string> row = Split(la[static_cast<std::size_t>(i) + 1]);
    for (std::size_t m = 0; m < MetricNames().size(); ++m) {
      EXPECT_EQ(io::ExactNumber(o.metrics[m]), row[first_metric + m]) << "sample " << i << " " << MetricNames()[m];
    }
  }
  EXPECT_EQ(batched, 14);  // hover_pd and circle
  EXPECT_EQ(scalar, 7);    // hover_pd_dopri5 (dopri5 is not batched)
}

TEST(SweepTest, SampleIDoesNotDependOnTheSampleCount) {
  const SweepConfig c = ReadSweepConfig(kData + "mixed.yaml");
  const fs::path a = TempDir("n5"), b = TempDir("n12");
  SweepOptions oa = Options(a, 2);
  oa.samples = 5;
  RunSweep(c, oa);
  RunSweep(c, Options(b, 1));
  const std::vector<std::string> la = Lines(ReadAll(a / "samples.csv")), lb = Lines(ReadAll(b / "samples.csv"));
  ASSERT_EQ(la.size(), 6u);
  for (std::size_t i = 0; i < la.size(); ++i) EXPECT_EQ(la[i], lb[i]);
  // Every varied input was drawn (none stays at a constant).
  const std::vector<std::string> header = Split(lb[0]);
  for (std::size_t k = 0; k < c.inputs.size(); ++k)
    EXPECT_NE(Split(lb[1])[2 + k], Split(lb[2])[2 + k]) << header[2 + k];
}

// The worst samples of a sweep, the row of each, and the scenario its replay file holds.
struct WorstRows {
  std::vector<long> index;
  std::vector<Scenario> scenario;
  std::vector<std::vector<std::string>> row;
  long first_metric{0};
  nlohmann::json summary;
};

WorstRows ReadWorst(const fs::path& out) {
  WorstRows w;
  w.summary = nlohmann::json::parse(ReadAll(out / "summary.json"));
  const std::vector<std::string> lines = Lines(ReadAll(out / "samples.csv"));
  const std::vector<std::string> header = Split(lines[0]);
  w.first_metric = std::find(header.begin(), header.end(), MetricNames()[0]) - header.begin();
  for (const auto& e : w.summary["worst"]) {
    w.index.push_back(e["index"].get<long>());
    w.scenario.push_back(io::ReadScenario((out / e["replay"].get<std::string>()).string()));
    w.row.push_back(Split(lines[static_cast<std::size_t>(w.index.back()) + 1]));
  }
  return w;
}

TEST(SweepTest, ReplayedWorstSampleGivesItsRow) {
  const SweepConfig c = ReadSweepConfig(kData + "mixed.yaml");
  // Scalar engine: `simulate` flies the file as the sweep flew the sample, so
  // the replay gives the row bit for bit (the writer round-trips every double).
  const fs::path scalar_out = TempDir("replay_scalar");
  SweepOptions so = Options(scalar_out, 2);
  so.engine = Engine::kScalar;
  RunSweep(c, so);
  const WorstRows ws = ReadWorst(scalar_out);
  ASSERT_FALSE(ws.index.empty());
  for (std::size_t i = 0; i < ws.index.size(); ++i) {
    const SampleOutcome o = Assess(ws.index[i], Simulate(ws.scenario[i]), c.limits);
    for (std::size_t m = 0; m < MetricNames().size(); ++m) {
      EXPECT_EQ(io::ExactNumber(o.metrics[m]), ws.row[i][ws.first_metric + m])
          << "sample " << ws.index[i] << " " << MetricNames()[m];
    }
    EXPECT_EQ(o.pass ? "1" : "0", ws.row[i].back());
  }
  // Batch engine: the file flown in a batch lane gives the row bit for bit, and
  // the scalar replay that summary.json reports is what Simulate() gives.
  const fs::path batch_out = TempDir("replay_batch");
  RunSweep(c, Options(batch_out, 2));
  const WorstRows wb = ReadWorst(batch_out);
  ASSERT_FALSE(wb.index.empty());
  for (std::size_t i = 0; i < wb.index.size(); ++i) {
    ASSERT_TRUE(FliesInBatch(wb.scenario[i], Engine::kBatch)) << "mixed.yaml is meant to be batchable";
    const SampleOutcome b =
        Assess(wb.index[i], SimulateBatch(std::span<const Scenario>(&wb.scenario[i], 1))[0], c.limits);
    for (std::size_t m = 0; m < MetricNames().size(); ++m) {
      EXPECT_EQ(io::ExactNumber(b.metrics[m]), wb.row[i][wb.first_metric + m])
          << "sample " << wb.index[i] << " " << MetricNames()[m];
    }
    const SampleOutcome s = Assess(wb.index[i], Simulate(wb.scenario[i]), c.limits);
    EXPECT_EQ(wb.summary["worst"][i]["replay_pos_rms_last_half_m"].get<double>(), s.metrics[kFailureMetric]);
    // The two engines agree to 1e-9 relative on a flight that is not chaotic
    // (the batched engine's own contract); these PD samples do not diverge.
    EXPECT_NEAR(s.metrics[kFailureMetric], b.metrics[kFailureMetric], 1e-9 * std::abs(b.metrics[kFailureMetric]));
  }
  // The two engines write the same samples, and every row agrees to that tolerance.
  const std::vector<std::string> ls = Lines(ReadAll(scalar_out / "samples.csv"));
  const std::vector<std::string> lb = Lines(ReadAll(batch_out / "samples.csv"));
  ASSERT_EQ(ls.size(), lb.size());
  for (std::size_t i = 1; i < ls.size(); ++i) {
    const std::vector<std::string> a = Split(ls[i]), b = Split(lb[i]);
    for (std::size_t m = 0; m < MetricNames().size(); ++m) {
      const double x = std::stod(a[ws.first_metric + m]), y = std::stod(b[ws.first_metric + m]);
      // 1e-9 relative plus 1e-15 absolute for quantities that are zero in one path.
      EXPECT_NEAR(x, y, 1e-9 * std::abs(x) + 1e-15) << "row " << i << " " << MetricNames()[m];
    }
  }
}

// Mass uniform on +-a of nominal, PD hover: |e_z| = |delta| g / kp, so the late
// position RMS X is uniform on [0, a g / kp] (x and y stay at rest).
TEST(SweepTest, PercentilesAndIntervalMatchTheClosedForm) {
  const SweepConfig c = ReadSweepConfig(kData + "pd_mass.yaml");
  const fs::path out = TempDir("pd_mass");
  const SweepTotals t = RunSweep(c, Options(out, 2));
  const double g = 9.81, kp = 18.0, a = 0.20;
  const double x_max = a * g / kp;
  const long n = t.samples;
  ASSERT_EQ(n, 200);
  // Per sample: the settled error of each drawn mass. The slow closed-loop
  // pole of s^2 + 10 s + 18 is -2.35 /s, so by the late half (t >= 4 s) the
  // transient is below e^-9.4 ~ 1e-4 of the step: 1e-3 relative is ample.
  const std::vector<std::string> lines = Lines(ReadAll(out / "samples.csv"));
  const std::vector<std::string> header = Split(lines[0]);
  const auto col = [&](const std::string& name) {
    return std::find(header.begin(), header.end(), name) - header.begin();
  };
  long expected_pass = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> row = Split(lines[i]);
    const double delta = std::stod(row[col("mass_pct")]) / 100.0;
    const double rms = std::stod(row[col("pos_rms_last_half_m")]);
    EXPECT_NEAR(rms, std::abs(delta) * g / kp, 1e-3 * x_max + 1e-6) << "sample " << i - 1;
    expected_pass += std::abs(delta) * g / kp <= c.limits.max_position_rms_last_half_m ? 1 : 0;
  }
  const nlohmann::json s = nlohmann::json::parse(ReadAll(out / "summary.json"));
  // Percentiles against the distribution: for the nearest-rank quantile of n
  // draws, F(x_q) has standard deviation sqrt(q (1 - q) / n); 4 of them plus
  // one rank of discreteness make a bound this seeded sample always meets by
  // a wide margin, while a wrong quantile (e.g. P90 for P50) is 10 sigma off.
  for (const auto& [key, q] : std::vector<std::pair<std::string, double>>{{"p50", 0.5}, {"p90", 0.9}, {"p99", 0.99}}) {
    const double x = s["metrics"]["pos_rms_last_half_m"][key].get<double>();
    EXPECT_NEAR(x / x_max, q, 4.0 * std::sqrt(q * (1.0 - q) / n) + 1.0 / n) << key;
  }
  EXPECT_LE(s["metrics"]["pos_rms_last_half_m"]["worst"].get<double>(), x_max * (1.0 + 1e-3));
  // The limit is half of x_max: the pass probability is 1/2 by construction.
  const double lo = s["pass"]["ci95"][0].get<double>(), hi = s["pass"]["ci95"][1].get<double>();
  EXPECT_EQ(s["pass"]["passed"].get<long>(), expected_pass);
  EXPECT_LT(lo, 0.5);
  EXPECT_GT(hi, 0.5);
  // Wilson's width at p ~ 1/2 is about 2 z sqrt(1 / (4 n)) = 0.139 for n = 200.
  EXPECT_NEAR(hi - lo, 2.0 * 1.959963984540054 * std::sqrt(0.25 / n), 0.01);
  // The mass is the only input, so it is the main driver of failures.
  EXPECT_EQ(s["main_driver"], "mass_pct");
}

TEST(StatisticsTest, WilsonIntervalKnownValues) {
  // k = 0: the upper end is z^2 / (n + z^2).
  const double z = 1.959963984540054;
  EXPECT_NEAR(WilsonInterval(0, 10).hi, z * z / (10 + z * z), 1e-15);
  EXPECT_EQ(WilsonInterval(0, 10).lo, 0.0);
  EXPECT_NEAR(WilsonInterval(10, 10).lo, 10.0 / (10 + z * z), 1e-15);
  // 50 of 100: centre 1/2, half-width z sqrt(1/4 + z^2/400) / (10 (1 + z^2/100)).
  const Interval i = WilsonInterval(50, 100);
  EXPECT_NEAR(0.5 * (i.lo + i.hi), 0.5, 1e-15);
  EXPECT_NEAR(0.5 * (i.hi - i.lo), z * std::sqrt(0.25 + z * z / 400.0) / (10.0 * (1.0 + z * z / 100.0)), 1e-15);
}

TEST(StatisticsTest, SpillSelectionEqualsSorting) {
  // Values of both signs, zeros, an infinity and NaNs in three columns.
  estimation::Rng gen(5);
  const int rows = 9000, width = 3;
  std::vector<double> data(static_cast<std::size_t>(rows * width));
  for (double& v : data) v = 3.0 * gen.Normal();
  data[4] = std::numeric_limits<double>::quiet_NaN();
  data[7] = 0.0;
  data[10] = -0.0;
  data[13] = std::numeric_limits<double>::infinity();
  const fs::path p = TempDir("spill.bin");
  {
    std::ofstream f(p, std::ios::binary);
    f.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size() * sizeof(double)));
  }
  std::vector<QuantileRequest> req;
  std::vector<std::vector<double>> sorted(width);
  for (int c = 0; c < width; ++c) {
    for (int r = 0; r < rows; ++r) {
      const double v = data[static_cast<std::size_t>(r * width + c)];
      if (!std::isnan(v)) sorted[c].push_back(v);
    }
    std::sort(sorted[c].begin(), sorted[c].end());
    const long n = static_cast<long>(sorted[c].size());
    for (long pm : {1L, 500L, 900L, 990L, 1000L}) req.push_back({c, NearestRank(pm, n), 0.0});
  }
  SelectFromSpill(p.string(), width, &req);
  for (const QuantileRequest& q : req) {
    EXPECT_EQ(q.value, sorted[q.column][static_cast<std::size_t>(q.rank - 1)]) << q.column << " rank " << q.rank;
  }
  EXPECT_EQ(NearestRank(500, 10), 5);
  EXPECT_EQ(NearestRank(900, 10), 9);
  EXPECT_EQ(NearestRank(990, 10), 10);
  EXPECT_EQ(NearestRank(990, 1000), 990);
  fs::remove(p);
}

TEST(SamplerTest, NormalDrawsAreTruncatedAndCentred) {
  Distribution d;
  d.kind = Distribution::Kind::kNormal;
  d.mean = 1.0;
  d.sigma = 2.0;
  EXPECT_EQ(DrawFrom(d, -1.0, 0.0), 1.0);  // Box-Muller radius sqrt(-2 ln 1) = 0
  // The largest u0 gives a radius of sqrt(2 * 53 ln 2) = 8.6 sigma: clamped at 4.
  // u1 = -1 maps to angle 0 (cos = 1), u1 = 0 to angle pi (cos = -1).
  EXPECT_EQ(DrawFrom(d, 1.0 - 0x1.0p-52, -1.0), 1.0 + 4.0 * 2.0);
  EXPECT_EQ(DrawFrom(d, 1.0 - 0x1.0p-52, 0.0), 1.0 - 4.0 * 2.0);
  Distribution u;
  u.min = -3.0;
  u.max = 5.0;
  EXPECT_EQ(DrawFrom(u, -1.0, 0.0), -3.0);
  EXPECT_EQ(DrawFrom(u, 0.0, 0.0), 1.0);
}

TEST(SamplerTest, EachDrawLandsWhereTheDocsSay) {
  const SweepConfig c = ReadSweepConfig(kData + "mixed.yaml");
  const SampleDraw d = DrawSample(c, 0);  // base 0: hover_pd
  const Scenario base = c.scenarios[0];
  const Scenario s = BuildSampleScenario(c, d);
  std::map<Quantity, double> v;
  for (std::size_t k = 0; k < c.inputs.size(); ++k) v[c.inputs[k].quantity] = d.values[k];
  const double m0 = base.vehicle.mass_kg;
  // Mass (abs, kg) and inertia (pct) at t = 0, then the payload step (pct of the nominal mass).
  ASSERT_EQ(s.disturbances.model_steps.size(), 3u);
  EXPECT_EQ(s.disturbances.model_steps[0].t_s, 0.0);
  EXPECT_EQ(s.disturbances.model_steps[0].mass_delta_kg, v[Quantity::kMass]);
  EXPECT_EQ(s.disturbances.model_steps[1].inertia_delta_fraction, v[Quantity::kInertia] / 100.0);
  EXPECT_EQ(s.disturbances.model_steps[2].t_s, v[Quantity::kPayloadTime]);
  EXPECT_EQ(s.disturbances.model_steps[2].mass_delta_kg, v[Quantity::kPayloadMass] / 100.0 * m0);
  // The controller keeps the nominal mass; drag (abs) moves vehicle and model alike.
  EXPECT_EQ(s.vehicle.mass_kg, m0);
  EXPECT_EQ(s.vehicle.drag_Ns_per_m.x(), base.vehicle.drag_Ns_per_m.x() + v[Quantity::kDrag]);
  ASSERT_EQ(s.disturbances.forces_W.size(), 1u);
  EXPECT_EQ(s.disturbances.forces_W[0].amplitude, Vec3d(v[Quantity::kForceX], 0.0, v[Quantity::kForceZ]));
  ASSERT_EQ(s.disturbances.torques_B.size(), 1u);
  EXPECT_EQ(s.disturbances.torques_B[0].amplitude, Vec3d(0.0, v[Quantity::kTorqueY], 0.0));
  ASSERT_EQ(s.disturbances.gusts_W.size(), 1u);
  EXPECT_EQ(s.disturbances.gusts_W[0].sigma_N, Vec3d::Constant(v[Quantity::kGustSigma]));
  EXPECT_EQ(s.disturbances.gusts_W[0].seed, d.gust_seed);
  EXPECT_NE(DrawSample(c, 1).gust_seed, d.gust_seed);  // random_seed defaults to true
  EXPECT_EQ(s.initial_state.p_WB, base.initial_state.p_WB + Vec3d(v[Quantity::kInitX], 0.0, 0.0));
  // Every draw stays inside its distribution's support.
  for (long i = 0; i < 200; ++i) {
    const SampleDraw di = DrawSample(c, i);
    for (std::size_t k = 0; k < c.inputs.size(); ++k) {
      EXPECT_GE(di.values[k], c.inputs[k].deviation.dist.Lowest());
      EXPECT_LE(di.values[k], c.inputs[k].deviation.dist.Highest());
    }
  }
}

TEST(SamplerTest, MotorLagAndComputationDelayDrawsLandOnTheVehicle) {
  const fs::path dir = TempDir("lag");
  fs::create_directories(dir);
  const fs::path file = dir / "lag.yaml";
  std::ofstream(file) << "schema: quadsmc.sweep/1\nseed: 4\nsamples: 50\nscenarios: [hover_realistic]\n"
                         "vary:\n  motor_time_constant: {uniform: [-30, 30], unit: pct}\n"
                         "  computation_delay_periods: {uniform: [0, 3]}\n";
  const SweepConfig c = ReadSweepConfig(file.string());
  ASSERT_EQ(c.inputs.size(), 2u);
  const VehicleParams& base = c.scenarios[0].vehicle;
  ASSERT_GT(base.motor_dynamics.time_constant_s, 0.0);  // the realistic vehicle has a lag to vary
  std::set<int> delays;
  for (long i = 0; i < 50; ++i) {
    const SampleDraw d = DrawSample(c, i);
    const Scenario s = BuildSampleScenario(c, d);
    EXPECT_EQ(s.vehicle.motor_dynamics.time_constant_s,
              base.motor_dynamics.time_constant_s * (1.0 + d.values[0] / 100.0));
    EXPECT_EQ(s.vehicle.computation_delay_periods,
              base.computation_delay_periods + static_cast<int>(std::floor(d.values[1])));
    EXPECT_GE(s.vehicle.computation_delay_periods - base.computation_delay_periods, 0);
    EXPECT_LE(s.vehicle.computation_delay_periods - base.computation_delay_periods, 3);
    delays.insert(s.vehicle.computation_delay_periods);
  }
  EXPECT_GE(delays.size(), 3u);  // seeded: 50 uniform draws over [0, 3] reach at least three of 0, 1, 2
  fs::remove_all(dir);
}

class SweepConfigErrors : public ::testing::Test {
 protected:
  std::string Error(const std::string& yaml) {
    const fs::path dir = TempDir("cfg");
    fs::create_directories(dir);
    const fs::path file = dir / "s.yaml";
    std::ofstream(file) << yaml;
    apps::SweepCommandOptions o;
    o.config = file.string();
    o.out_dir = (dir / "out").string();
    o.plots = false;
    o.progress = false;
    std::ostringstream sink;
    try {
      apps::RunSweepCommand(o, sink);
    } catch (const io::InputError& e) {
      EXPECT_FALSE(fs::exists(dir / "out")) << "no output folder on bad input";
      // Without the config's path when the message starts with it (a scenario's own error names its file).
      const std::string what = e.what();
      return what.rfind(file.string(), 0) == 0 ? what.substr(file.string().size()) : what;
    }
    return "no error";
  }
};

TEST_F(SweepConfigErrors, NameFileLineAndField) {
  const std::string head = "schema: quadsmc.sweep/1\nscenarios: [helix]\n";
  EXPECT_EQ(Error(head + "sampels: 3\n"), ":3: field 'sampels': unknown field");
  EXPECT_EQ(Error(head + "vary:\n  mass: {uniform: [20, -20]}\n"),
            ":4: field 'vary.mass.uniform': min must not exceed max");
  EXPECT_EQ(Error(head + "vary:\n  mass: {uniform: [-20, 20], unit: percent}\n").substr(0, 27),
            ":4: field 'vary.mass.unit':");
  EXPECT_NE(Error(head + "vary:\n  mass: {uniform: [-120, 20]}\n").find(":4: field 'vary.mass': the lowest draw"),
            std::string::npos);
  EXPECT_NE(Error(head + "vary:\n  com_offset: {uniform: [0, 0.01]}\n").find("no centre-of-mass offset"),
            std::string::npos);
  EXPECT_EQ(Error(head + "limits: {max_tilt_deg: -5}\n").substr(0, 31), ":3: field 'limits.max_tilt_deg'");
  EXPECT_NE(Error("schema: quadsmc.sweep/1\nscenarios: [no_such_scenario]\n").find("not a built-in scenario"),
            std::string::npos);
}

// Found by fuzz_sweep_config: a scenario name longer than the system's file-name limit made the
// file lookup throw std::filesystem::filesystem_error out of the parser. It is an unknown name.
TEST_F(SweepConfigErrors, ANameLongerThanAFileNameCanBeIsAnUnknownScenario) {
  EXPECT_NE(Error("schema: quadsmc.sweep/1\nscenarios: [" + std::string(300, 'x') + "]\n").find("not a built-in scenario"),
            std::string::npos);
  EXPECT_THROW(ReadSweepConfig(kData + "fuzz_sweep_config_long_scenario_name.yaml"), io::InputError);
}

// Found by fuzz_sweep_config: a scenario name with a control character in it (yaml-cpp read the
// file's NUL byte as a line break) became the "file" of the error, whose message then spanned two
// lines. Every InputError is one line of printable text.
TEST(SweepConfigFindings, AControlCharacterInANameStaysOutOfTheMessage) {
  try {
    ReadSweepConfig(kData + "fuzz_sweep_config_nul_in_name.yaml");
    ADD_FAILURE() << "accepted";
  } catch (const io::InputError& e) {
    const std::string w = e.what();
    for (const char c : w) EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7f) << static_cast<int>(c) << " in: " << w;
  }
}

}  // namespace
}  // namespace quadsmc::sweep
