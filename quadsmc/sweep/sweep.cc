#include "quadsmc/sweep/sweep.h"

#include <unistd.h>

#include <csignal>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/task_arena.h>
#include <nlohmann/json.hpp>

#include "quadsmc/core/batch/batch_simulator.h"
#include "quadsmc/core/estimated_simulation.h"
#include "quadsmc/io/atomic_file.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/plots.h"
#include "quadsmc/io/scenario_writer.h"
#include "quadsmc/sweep/sampler.h"
#include "quadsmc/sweep/statistics.h"

namespace quadsmc::sweep {

namespace fs = std::filesystem;

const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = {"pos_rms_last_half_m",
                                                 "pos_rms_last_half_x_m",
                                                 "pos_rms_last_half_y_m",
                                                 "pos_rms_last_half_z_m",
                                                 "pos_mae_x_m",
                                                 "pos_mae_y_m",
                                                 "pos_mae_z_m",
                                                 "pos_iae_x_ms",
                                                 "pos_iae_y_ms",
                                                 "pos_iae_z_ms",
                                                 "att_rms_last_half",
                                                 "max_tilt_deg",
                                                 "motor_saturation_share",
                                                 "isci_u1_N2s",
                                                 "isci_u2_N2m2s",
                                                 "isci_u3_N2m2s",
                                                 "isci_u4_N2m2s",
                                                 "chattering_u1_Nps",
                                                 "chattering_u2_Nmps",
                                                 "chattering_u3_Nmps",
                                                 "chattering_u4_Nmps"};
  return names;
}

namespace {

std::vector<double> MetricValues(const RunMetrics& m) {
  std::vector<double> v;
  v.reserve(MetricNames().size());
  v.push_back(io::PositionRmsLastHalf(m));
  for (int a = 0; a < 3; ++a) v.push_back(m.position[a].rms_last_half);
  for (int a = 0; a < 3; ++a) v.push_back(m.position[a].mae);
  for (int a = 0; a < 3; ++a) v.push_back(m.position[a].iae);
  v.push_back(m.attitude_error_rms_last_half);
  v.push_back(m.max_tilt_rad * 180.0 / M_PI);
  v.push_back(m.motor_saturation_share);
  for (int k = 0; k < 4; ++k) v.push_back(m.inputs[k].isci);
  for (int k = 0; k < 4; ++k) v.push_back(m.inputs[k].chattering);
  return v;
}

std::string Num(double v) { return io::ExactNumber(v); }

std::string Fixed(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

}  // namespace

SampleOutcome Assess(long index, const SimulationResult& r, const io::ValidationLimits& limits) {
  SampleOutcome o;
  o.index = index;
  o.diverged = r.diverged;
  o.diverged_at_s = r.diverged ? r.diverged_at_s : 0.0;
  o.metrics = MetricValues(r.metrics);
  o.pass = !r.diverged && io::LimitProblems(r.metrics, limits).empty();
  if (r.diverged) {
    o.severity = std::numeric_limits<double>::infinity();
  } else {
    const double a = io::PositionRmsLastHalf(r.metrics) / limits.max_position_rms_last_half_m;
    const double b = r.metrics.attitude_error_rms_last_half / limits.max_attitude_rms_last_half;
    const double c = r.metrics.max_tilt_rad / limits.max_tilt_rad;
    // A NaN (no late half) counts as the worst case, as LimitProblems does.
    o.severity = (std::isnan(a) || std::isnan(b)) ? std::numeric_limits<double>::infinity() : std::max({a, b, c});
  }
  return o;
}

Scenario SampleScenario(const SweepConfig& c, const SampleDraw& d) {
  Scenario s = BuildSampleScenario(c, d);
  if (const std::string problem = ValidateScenario(s); !problem.empty()) {
    throw std::runtime_error("sample " + std::to_string(d.index) + " (" + s.name +
                             ") is not a valid scenario: " + problem);
  }
  return s;
}

Scenario SampleScenario(const SweepConfig& c, long index) { return SampleScenario(c, DrawSample(c, index)); }

bool FliesInBatch(const Scenario& s, Engine engine) {
  return engine == Engine::kBatch && BatchUnsupportedReason(s).empty();
}

namespace {

SimulationResult SimulateScalar(const Scenario& s) {
  return s.state == StateSource::kEstimated ? SimulateEstimated(s) : Simulate(s);
}

}  // namespace

SampleOutcome RunSample(const SweepConfig& c, long index) {
  SampleDraw d = DrawSample(c, index);
  SampleOutcome o = Assess(index, SimulateScalar(SampleScenario(c, d)), c.limits);
  o.draw = std::move(d);
  return o;
}

void EvaluateChunk(const SweepConfig& c, Engine engine, long first, long count, SampleOutcome* out) {
  std::vector<Scenario> scenarios;
  scenarios.reserve(static_cast<std::size_t>(count));
  for (long k = 0; k < count; ++k) {
    out[k].draw = DrawSample(c, first + k);
    scenarios.push_back(SampleScenario(c, out[k].draw));
  }
  // Tasks: blocks of up to kBatchLanes batchable samples that can share a batch
  // (same rates, duration and integrator), and single scalar samples. Grouping
  // changes no result: a lane does not depend on its neighbours.
  std::vector<std::vector<std::size_t>> groups;
  std::vector<std::vector<std::size_t>> tasks;
  for (std::size_t k = 0; k < scenarios.size(); ++k) {
    if (!FliesInBatch(scenarios[k], engine)) {
      tasks.push_back({k});
      continue;
    }
    auto g = std::find_if(groups.begin(), groups.end(), [&](const std::vector<std::size_t>& grp) {
      return BatchIncompatibility(scenarios[grp.front()], scenarios[k]).empty();
    });
    if (g == groups.end()) {
      groups.push_back({k});
    } else {
      g->push_back(k);
    }
  }
  for (const std::vector<std::size_t>& grp : groups) {
    for (std::size_t b = 0; b < grp.size(); b += kBatchLanes) {
      tasks.emplace_back(grp.begin() + static_cast<long>(b),
                         grp.begin() + static_cast<long>(std::min(grp.size(), b + kBatchLanes)));
    }
  }
  tbb::parallel_for(std::size_t{0}, tasks.size(), [&](std::size_t t) {
    const std::vector<std::size_t>& task = tasks[t];
    if (!FliesInBatch(scenarios[task.front()], engine)) {
      const std::size_t k = task.front();
      SampleDraw d = std::move(out[k].draw);
      out[k] = Assess(first + static_cast<long>(k), SimulateScalar(scenarios[k]), c.limits);
      out[k].draw = std::move(d);
      return;
    }
    std::vector<Scenario> lanes;
    lanes.reserve(task.size());
    for (std::size_t k : task) lanes.push_back(scenarios[k]);
    const std::vector<SimulationResult> r = SimulateBatch(lanes);
    for (std::size_t j = 0; j < task.size(); ++j) {
      SampleDraw d = std::move(out[task[j]].draw);
      out[task[j]] = Assess(first + static_cast<long>(task[j]), r[j], c.limits);
      out[task[j]].draw = std::move(d);
    }
  });
}

namespace {

double SeedBits(std::uint64_t seed) {
  double d;
  std::memcpy(&d, &seed, sizeof d);
  return d;
}

std::uint64_t SeedOf(double bits) {
  std::uint64_t u;
  std::memcpy(&u, &bits, sizeof u);
  return u;
}

constexpr std::size_t kPackedHead = 8;  // index, diverged, diverged_at_s, pass, severity, base, 2 seeds

}  // namespace

std::vector<double> PackOutcomes(const std::vector<SampleOutcome>& v) {
  std::vector<double> flat;
  for (const SampleOutcome& o : v) {
    flat.push_back(static_cast<double>(o.index));
    flat.push_back(o.diverged ? 1.0 : 0.0);
    flat.push_back(o.diverged_at_s);
    flat.push_back(o.pass ? 1.0 : 0.0);
    flat.push_back(o.severity);
    flat.push_back(static_cast<double>(o.draw.base));
    flat.push_back(SeedBits(o.draw.gust_seed));
    flat.push_back(SeedBits(o.draw.sensor_seed));
    flat.insert(flat.end(), o.draw.values.begin(), o.draw.values.end());
    flat.insert(flat.end(), o.metrics.begin(), o.metrics.end());
  }
  return flat;
}

std::vector<SampleOutcome> UnpackOutcomes(const std::vector<double>& flat, std::size_t inputs) {
  const std::size_t width = kPackedHead + inputs + MetricNames().size();
  if (flat.size() % width != 0) throw std::runtime_error("malformed sample results message");
  std::vector<SampleOutcome> v(flat.size() / width);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const double* p = flat.data() + i * width;
    v[i].index = static_cast<long>(p[0]);
    v[i].diverged = p[1] != 0.0;
    v[i].diverged_at_s = p[2];
    v[i].pass = p[3] != 0.0;
    v[i].severity = p[4];
    v[i].draw.index = v[i].index;
    v[i].draw.base = static_cast<int>(p[5]);
    v[i].draw.gust_seed = SeedOf(p[6]);
    v[i].draw.sensor_seed = SeedOf(p[7]);
    v[i].draw.values.assign(p + kPackedHead, p + kPackedHead + inputs);
    v[i].metrics.assign(p + kPackedHead + inputs, p + width);
  }
  return v;
}

// ---------------------------------------------------------------------------

struct ResultSink::Impl {
  struct InputStats {
    Correlation with_failure;  ///< x against the 0/1 failure indicator, every sample
    Correlation with_metric;   ///< x against the failure metric, samples that did not diverge
    double sum_if_fail{0.0}, sum_if_pass{0.0};
    std::array<long, 4> bin_n{}, bin_fail{};
    double lo{0.0}, hi{0.0};  ///< bin range
  };

  const SweepConfig& c;
  SweepOptions o;
  std::string dir;
  long total;
  std::ofstream csv;
  std::FILE* spill{nullptr};
  long consumed{0}, passed{0}, diverged{0};
  std::vector<long> finite_count;
  std::vector<double> worst_value;
  std::vector<InputStats> inputs;
  std::vector<SampleOutcome> worst;  ///< severity descending, index ascending
  std::chrono::steady_clock::time_point start{std::chrono::steady_clock::now()}, last_print{start};
  bool tty{isatty(2) != 0};

  Impl(const SweepConfig& cfg, const SweepOptions& opt, std::string d, long n)
      : c(cfg), o(opt), dir(std::move(d)), total(n) {
    csv.open(fs::path(dir) / "samples.csv", std::ios::binary);
    spill = std::fopen((fs::path(dir) / "samples.spill").string().c_str(), "wb");
    if (!csv || !spill) throw std::runtime_error("cannot write into " + dir);
    csv << "index,scenario";
    for (const VariedInput& in : c.inputs) csv << ',' << in.column;
    if (c.random_gust_seed && HasGust()) csv << ",gust_seed";
    if (c.random_sensor_seed) csv << ",sensor_seed";
    for (const std::string& m : MetricNames()) csv << ',' << m;
    csv << ",diverged,diverged_at_s,severity,pass\n";
    finite_count.assign(MetricNames().size(), 0);
    worst_value.assign(MetricNames().size(), -std::numeric_limits<double>::infinity());
    inputs.resize(c.inputs.size());
    for (std::size_t k = 0; k < c.inputs.size(); ++k) {
      const Distribution& dist = c.inputs[k].deviation.dist;
      // Normal inputs: bins over mean +- 2 sigma, the outer bins open-ended.
      inputs[k].lo = dist.kind == Distribution::Kind::kUniform ? dist.min : dist.mean - 2.0 * dist.sigma;
      inputs[k].hi = dist.kind == Distribution::Kind::kUniform ? dist.max : dist.mean + 2.0 * dist.sigma;
    }
  }
  ~Impl() {
    if (spill) std::fclose(spill);
  }
  bool HasGust() const {
    for (const VariedInput& in : c.inputs) {
      if (in.quantity == Quantity::kGustSigma) return true;
    }
    return false;
  }

  void Consume(const SampleOutcome& r) {
    if (r.index != consumed || r.draw.index != r.index || r.draw.values.size() != c.inputs.size()) {
      throw std::logic_error("sweep results out of order or without their draw");
    }
    const SampleDraw& d = r.draw;
    csv << r.index << ',' << c.scenario_names[static_cast<std::size_t>(d.base)];
    for (double v : d.values) csv << ',' << Num(v);
    if (c.random_gust_seed && HasGust()) csv << ',' << d.gust_seed;
    if (c.random_sensor_seed) csv << ',' << d.sensor_seed;
    for (double v : r.metrics) csv << ',' << Num(v);
    csv << ',' << (r.diverged ? 1 : 0) << ',' << Num(r.diverged_at_s) << ',' << Num(r.severity) << ','
        << (r.pass ? 1 : 0) << '\n';
    // Spill: the metrics of runs that completed (NaN for diverged ones), for the percentiles.
    std::vector<double> row = r.metrics;
    for (std::size_t m = 0; m < row.size(); ++m) {
      if (r.diverged) row[m] = std::numeric_limits<double>::quiet_NaN();
      if (std::isnan(row[m])) continue;
      ++finite_count[m];
      worst_value[m] = std::max(worst_value[m], row[m]);
    }
    if (std::fwrite(row.data(), sizeof(double), row.size(), spill) != row.size()) {
      throw std::runtime_error("cannot write the spill file in " + dir);
    }
    passed += r.pass ? 1 : 0;
    diverged += r.diverged ? 1 : 0;
    const double fail = r.pass ? 0.0 : 1.0;
    const double metric = r.metrics[kFailureMetric];
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      InputStats& s = inputs[k];
      const double x = d.values[k];
      s.with_failure.Add(x, fail);
      if (!r.diverged && std::isfinite(metric)) s.with_metric.Add(x, metric);
      (r.pass ? s.sum_if_pass : s.sum_if_fail) += x;
      int bin = s.hi > s.lo ? static_cast<int>(std::floor(4.0 * (x - s.lo) / (s.hi - s.lo))) : 0;
      bin = std::clamp(bin, 0, 3);
      ++s.bin_n[bin];
      s.bin_fail[bin] += r.pass ? 0 : 1;
    }
    auto worse = [](const SampleOutcome& a, const SampleOutcome& b) {
      return a.severity > b.severity || (a.severity == b.severity && a.index < b.index);
    };
    if (static_cast<int>(worst.size()) < o.worst || (!worst.empty() && worse(r, worst.back()))) {
      worst.insert(std::upper_bound(worst.begin(), worst.end(), r, worse), r);
      if (static_cast<int>(worst.size()) > o.worst) worst.pop_back();
    }
    ++consumed;
    Progress(false);
  }

  void Progress(bool final) {
    if (!o.progress) return;
    const auto now = std::chrono::steady_clock::now();
    // Wall time is only displayed; it decides nothing.
    const double since = std::chrono::duration<double>(now - last_print).count();
    if (!final && since < (tty ? 0.5 : 10.0)) return;
    last_print = now;
    const double elapsed = std::chrono::duration<double>(now - start).count();
    const double rate = elapsed > 0.0 ? consumed / elapsed : 0.0;
    const double eta = rate > 0.0 ? (total - consumed) / rate : 0.0;
    std::cerr << (tty ? "\r" : "") << "sweep: " << consumed << "/" << total << " samples ("
              << Fixed("%.1f", 100.0 * consumed / total) << " %), " << Fixed("%.1f", rate) << " samples/s, ETA "
              << Fixed("%.0f", eta) << " s, " << (consumed - passed) << " failed" << (tty && !final ? "" : "\n")
              << std::flush;
  }

  // What Finish derives once every sample is in.
  struct Findings {
    std::vector<QuantileRequest> quantiles;  ///< P50, P90, P99 of every metric with finite values, in order
    std::vector<std::string> replay;         ///< the worst samples' replay files, relative to dir
    std::vector<SampleOutcome> replayed;     ///< the worst samples flown as `simulate` flies them
    int main_driver{-1};                     ///< index into c.inputs; -1: none
    Interval ci;                             ///< 95 % Wilson interval of the pass rate
  };

  SweepTotals Finish();
  std::vector<QuantileRequest> MetricQuantiles() const;
  void WriteWorstReplays(Findings& f) const;
  int MainDriver() const;
  nlohmann::ordered_json SummaryJson(const Findings& f) const;
  std::string ReportMarkdown(const Findings& f) const;
  void WritePlots(int main_driver) const;
};

namespace {

nlohmann::ordered_json DistributionJson(const VariedInput& in) {
  nlohmann::ordered_json j;
  j["column"] = in.column;
  const Distribution& d = in.deviation.dist;
  if (d.kind == Distribution::Kind::kUniform) {
    j["distribution"] = "uniform";
    j["min"] = d.min;
    j["max"] = d.max;
  } else {
    j["distribution"] = "normal (truncated at 4 sigma)";
    j["mean"] = d.mean;
    j["sigma"] = d.sigma;
  }
  return j;
}

// NaN and inf become null in JSON; written explicitly so that readers see why.
nlohmann::ordered_json JsonNumber(double v) {
  if (std::isfinite(v)) return v;
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return nullptr;
}

}  // namespace

SweepTotals ResultSink::Impl::Finish() {
  Progress(true);
  csv.close();
  std::fclose(spill);
  spill = nullptr;
  if (!csv) throw std::runtime_error("cannot write samples.csv in " + dir);
  const std::string spill_path = (fs::path(dir) / "samples.spill").string();
  Findings f;
  f.quantiles = MetricQuantiles();
  SelectFromSpill(spill_path, static_cast<int>(MetricNames().size()), &f.quantiles);
  fs::remove(spill_path);
  WriteWorstReplays(f);
  f.main_driver = MainDriver();
  f.ci = WilsonInterval(passed, consumed);
  io::WriteFileAtomic((fs::path(dir) / "summary.json").string(), SummaryJson(f).dump(2) + "\n");
  io::WriteFileAtomic((fs::path(dir) / "report.md").string(), ReportMarkdown(f));
  if (o.plots) WritePlots(f.main_driver);
  return {consumed, passed, diverged};
}

// The nearest-rank P50, P90 and P99 of every metric with finite values; their
// values are selected from the spill file.
std::vector<QuantileRequest> ResultSink::Impl::MetricQuantiles() const {
  const int width = static_cast<int>(MetricNames().size());
  const long per_mille[3] = {500, 900, 990};
  std::vector<QuantileRequest> req;
  for (int m = 0; m < width; ++m) {
    if (finite_count[m] == 0) continue;
    for (long pm : per_mille) req.push_back({m, NearestRank(pm, finite_count[m]), 0.0});
  }
  return req;
}

// Replay files of the worst samples.
void ResultSink::Impl::WriteWorstReplays(Findings& f) const {
  fs::create_directories(fs::path(dir) / "worst");
  // `quadsmc simulate` replays a file with the scalar simulator; a row flown in
  // a batch lane agrees with it to about 1e-9 relative (not bit for bit), so
  // each worst sample is also flown here as `simulate` will, and both are reported.
  for (const SampleOutcome& w : worst) {
    const std::string rel = "worst/sample_" + std::to_string(w.index) + ".yaml";
    const Scenario s = SampleScenario(c, w.draw);
    io::WriteFileAtomic((fs::path(dir) / rel).string(), io::ScenarioToYaml(s));
    f.replay.push_back(rel);
    f.replayed.push_back(FliesInBatch(s, o.engine) ? RunSample(c, w.index) : w);
  }
}

// Sensitivity: the input whose value correlates most with failing (with the
// failure metric when nothing failed) is the main driver.
int ResultSink::Impl::MainDriver() const {
  int main_driver = -1;
  double best = -1.0;
  const bool any_fail = passed < consumed;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const double r = any_fail ? inputs[k].with_failure.Value() : inputs[k].with_metric.Value();
    if (std::isfinite(r) && std::abs(r) > best) best = std::abs(r), main_driver = static_cast<int>(k);
  }
  return main_driver;
}

nlohmann::ordered_json ResultSink::Impl::SummaryJson(const Findings& f) const {
  const std::vector<std::string>& names = MetricNames();
  const int width = static_cast<int>(names.size());
  const std::vector<QuantileRequest>& req = f.quantiles;
  const Interval& ci = f.ci;
  nlohmann::ordered_json j;
  j["schema"] = "quadsmc.sweep-summary/1";
  j["config"] = c.source;
  j["seed"] = c.seed;
  j["samples"] = consumed;
  j["scenarios"] = c.scenario_names;
  j["gains"] = o.gains_note;
  j["engine"] = o.engine == Engine::kBatch ? "batch" : "scalar";
  j["inputs"] = nlohmann::ordered_json::array();
  for (const VariedInput& in : c.inputs) j["inputs"].push_back(DistributionJson(in));
  j["limits"] = {{"max_position_rms_last_half_m", c.limits.max_position_rms_last_half_m},
                 {"max_attitude_rms_last_half", c.limits.max_attitude_rms_last_half},
                 {"max_tilt_deg", c.limits.max_tilt_rad * 180.0 / M_PI}};
  j["pass"] = {{"passed", passed},       {"failed", consumed - passed},
               {"diverged", diverged},   {"rate", consumed > 0 ? static_cast<double>(passed) / consumed : 0.0},
               {"ci95", {ci.lo, ci.hi}}, {"ci_method", "Wilson score"}};
  nlohmann::ordered_json metrics;
  std::size_t q = 0;
  for (int m = 0; m < width; ++m) {
    nlohmann::ordered_json e;
    e["n"] = finite_count[m];
    if (finite_count[m] > 0) {
      e["p50"] = JsonNumber(req[q].value);
      e["p90"] = JsonNumber(req[q + 1].value);
      e["p99"] = JsonNumber(req[q + 2].value);
      e["worst"] = JsonNumber(worst_value[m]);
      q += 3;
    }
    metrics[names[m]] = e;
  }
  j["metrics"] = metrics;
  j["worst"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < worst.size(); ++i) {
    const SampleOutcome& w = worst[i];
    j["worst"].push_back({{"index", w.index},
                          {"scenario", c.scenario_names[static_cast<std::size_t>(w.draw.base)]},
                          {"severity", JsonNumber(w.severity)},
                          {"diverged", w.diverged},
                          {"pos_rms_last_half_m", JsonNumber(w.metrics[kFailureMetric])},
                          {"replay", f.replay[i]},
                          {"replay_diverged", f.replayed[i].diverged},
                          {"replay_pos_rms_last_half_m", JsonNumber(f.replayed[i].metrics[kFailureMetric])}});
  }
  j["sensitivity"] = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const InputStats& s = inputs[k];
    const long fails = consumed - passed;
    nlohmann::ordered_json e;
    e["input"] = c.inputs[k].column;
    e["corr_with_failure"] = JsonNumber(s.with_failure.Value());
    e["corr_with_pos_rms"] = JsonNumber(s.with_metric.Value());
    e["mean_if_fail"] = JsonNumber(fails > 0 ? s.sum_if_fail / fails : std::nan(""));
    e["mean_if_pass"] = JsonNumber(passed > 0 ? s.sum_if_pass / passed : std::nan(""));
    e["bins"] = nlohmann::ordered_json::array();
    for (int b = 0; b < 4; ++b) {
      const double lo = s.lo + (s.hi - s.lo) * b / 4.0, hi = s.lo + (s.hi - s.lo) * (b + 1) / 4.0;
      e["bins"].push_back({{"from", b == 0 ? JsonNumber(-INFINITY) : JsonNumber(lo)},
                           {"to", b == 3 ? JsonNumber(INFINITY) : JsonNumber(hi)},
                           {"n", s.bin_n[b]},
                           {"failed", s.bin_fail[b]}});
    }
    j["sensitivity"].push_back(e);
  }
  j["main_driver"] = f.main_driver >= 0 ? nlohmann::ordered_json(c.inputs[f.main_driver].column) : nullptr;
  return j;
}

// report.md: the same numbers for a reader.
std::string ResultSink::Impl::ReportMarkdown(const Findings& f) const {
  const std::vector<std::string>& names = MetricNames();
  const int width = static_cast<int>(names.size());
  const std::vector<QuantileRequest>& req = f.quantiles;
  const Interval& ci = f.ci;
  std::ostringstream r;
  r << "# Robustness sweep\n\n" << consumed << " samples (seed " << c.seed << ") over";
  for (const std::string& n : c.scenario_names) r << " " << n;
  r << "; gains: " << o.gains_note << ".\n\n"
    << "## Pass rate\n\n"
    << passed << " of " << consumed << " samples pass (" << Fixed("%.2f", 100.0 * passed / consumed)
    << " %); 95 % confidence interval (Wilson) " << Fixed("%.2f", 100.0 * ci.lo) << " % to "
    << Fixed("%.2f", 100.0 * ci.hi) << " %. " << diverged << " diverged.\n\n"
    << "A sample passes when it does not diverge, its late-half position RMS is at most "
    << Num(c.limits.max_position_rms_last_half_m) << " m, its late-half attitude error RMS at most "
    << Num(c.limits.max_attitude_rms_last_half) << " and its tilt at most "
    << Fixed("%.1f", c.limits.max_tilt_rad * 180.0 / M_PI) << " deg.\n\n"
    << "## Metrics (samples that did not diverge; nearest-rank percentiles)\n\n"
    << "| metric | n | P50 | P90 | P99 | worst |\n|---|---|---|---|---|---|\n";
  std::size_t q = 0;
  for (int m = 0; m < width; ++m) {
    r << "| " << names[m] << " | " << finite_count[m];
    if (finite_count[m] > 0) {
      r << " | " << Fixed("%.4g", req[q].value) << " | " << Fixed("%.4g", req[q + 1].value) << " | "
        << Fixed("%.4g", req[q + 2].value) << " | " << Fixed("%.4g", worst_value[m]) << " |\n";
      q += 3;
    } else {
      r << " | | | | |\n";
    }
  }
  r << "\n## Worst samples\n\nReplay one with `quadsmc simulate --scenario <file> --out <dir>`. "
    << (o.engine == Engine::kBatch
            ? "The sweep flew every sample the batched engine supports in its lanes; `simulate` flies the same "
              "scenario with the scalar simulator, which agrees with it to about 1e-9 relative on a well-behaved "
              "flight (a chaotic one, near divergence, can drift further), so both figures are given.\n\n"
            : "The sweep flew every sample with the scalar simulator, as `simulate` does: a replay gives the row "
              "bit for bit.\n\n")
    << "| sample | scenario | severity | diverged | late position RMS [m] | replayed by simulate [m] | replay |\n"
    << "|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < worst.size(); ++i) {
    const SampleOutcome& w = worst[i];
    r << "| " << w.index << " | " << c.scenario_names[static_cast<std::size_t>(w.draw.base)] << " | "
      << Fixed("%.3g", w.severity) << " | " << (w.diverged ? "yes" : "no") << " | "
      << Fixed("%.4g", w.metrics[kFailureMetric]) << " | "
      << (f.replayed[i].diverged ? std::string("diverged") : Fixed("%.4g", f.replayed[i].metrics[kFailureMetric]))
      << " | [" << f.replay[i] << "](" << f.replay[i] << ") |\n";
  }
  r << "\n## What drives the failures\n\n"
    << "Correlation of each varied input with failing (0/1) and with the late position RMS; failures per quarter "
       "of the input's range (normal inputs: mean +- 2 sigma, outer quarters open).\n\n"
    << "| input | corr. with failing | corr. with pos. RMS | mean if fail | mean if pass | failed per quarter |\n"
    << "|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    const InputStats& s = inputs[k];
    const long fails = consumed - passed;
    r << "| " << c.inputs[k].column << " | " << Fixed("%.3f", s.with_failure.Value()) << " | "
      << Fixed("%.3f", s.with_metric.Value()) << " | " << (fails > 0 ? Fixed("%.4g", s.sum_if_fail / fails) : "")
      << " | " << (passed > 0 ? Fixed("%.4g", s.sum_if_pass / passed) : "") << " |";
    for (int b = 0; b < 4; ++b) r << " " << s.bin_fail[b] << "/" << s.bin_n[b];
    r << " |\n";
  }
  if (f.main_driver >= 0) r << "\nMain driver: **" << c.inputs[f.main_driver].column << "**.\n";
  if (o.plots) {
    r << "\n## Plots\n\n![CDFs](cdf.png)\n\n![Histograms](histograms.png)\n\n";
    if (f.main_driver >= 0) r << "![Main driver against the late position RMS](driver_scatter.png)\n";
  }
  return r.str();
}

void ResultSink::Impl::WritePlots(int main_driver) const {
  // gnuplot reads samples.csv itself; columns are found by position.
  const int first_metric = 3 + static_cast<int>(c.inputs.size()) + (c.random_gust_seed && HasGust() ? 1 : 0) +
                           (c.random_sensor_seed ? 1 : 0);
  auto col = [&](const std::string& name) {
    const auto& n = MetricNames();
    return first_metric + static_cast<int>(std::find(n.begin(), n.end(), name) - n.begin());
  };
  const int diverged_col = first_metric + static_cast<int>(MetricNames().size());
  std::ostringstream gp;
  gp << "set datafile separator ','\nset terminal pngcairo size 1200,400\nset grid\nset key off\n"
     << "ok(x) = (column(" << diverged_col << ") == 0 ? x : NaN)\n"
     << "set output 'cdf.png'\nset multiplot layout 1,3\nset ylabel 'share of samples'\n";
  const char* key[3] = {"pos_rms_last_half_m", "att_rms_last_half", "max_tilt_deg"};
  const char* label[3] = {"late position RMS [m]", "late attitude RMS [-]", "max tilt [deg]"};
  for (int k = 0; k < 3; ++k) {
    gp << "set xlabel '" << label[k] << "'\nplot 'samples.csv' every ::1 using (ok($" << col(key[k]) << ")):(1.0/"
       << consumed << ") smooth cumulative with lines lw 2\n";
  }
  gp << "unset multiplot\nset output 'histograms.png'\nset multiplot layout 1,3\nset ylabel 'samples'\n"
     << "set style fill solid 0.5\n";
  for (int k = 0; k < 3; ++k) {
    const double w = std::max(worst_value[col(key[k]) - first_metric], 1e-12) / 40.0;
    gp << "set xlabel '" << label[k] << "'\nbw = " << Num(w)
       << "\nset boxwidth bw\nplot 'samples.csv' every ::1 using (bw*floor(ok($" << col(key[k])
       << ")/bw)+bw/2):(1.0) smooth freq with boxes\n";
  }
  gp << "unset multiplot\n";
  if (main_driver >= 0) {
    gp << "set terminal pngcairo size 800,600\nset output 'driver_scatter.png'\nset xlabel '"
       << c.inputs[main_driver].column << "' noenhanced\nset ylabel 'late position RMS [m]'\nset logscale y\n"
       << "plot 'samples.csv' every ::1 using " << 3 + main_driver << ":(ok($" << col(key[0])
       << ")) with points pt 7 ps 0.4\n";
  }
  // The project's one gnuplot runner: a pipe, no shell; it also keeps plots.gp in the output.
  const std::string warning = io::RunGnuplot(dir, "plots.gp", gp.str());
  if (!warning.empty()) std::cerr << "sweep: " << warning << "\n";
}

ResultSink::ResultSink(const SweepConfig& c, const SweepOptions& o, std::string dir, long total)
    : impl_(new Impl(c, o, std::move(dir), total)) {}
ResultSink::~ResultSink() { delete impl_; }
void ResultSink::Consume(const SampleOutcome& r) { impl_->Consume(r); }
SweepTotals ResultSink::Finish() { return impl_->Finish(); }
long ResultSink::consumed() const { return impl_->consumed; }

// ---------------------------------------------------------------------------

namespace {
volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnStopSignal(int) { g_stop = 1; }
}  // namespace

void InstallStopHandlers() {
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
}

bool StopRequested() { return g_stop != 0; }

void ThrowIfStopped() {
  if (StopRequested()) {
    throw std::runtime_error(
        "sweep stopped by a signal (interrupted, cancelled, or an MPI rank died); no output written");
  }
}

void RunLocal(const SweepConfig& c, const SweepOptions& o, long total, ResultSink* sink) {
  const int threads = o.threads > 0 ? o.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  // A window of chunks is evaluated in parallel (dynamically scheduled), then
  // written in order: memory is bounded by the window, not by the sample count.
  const long window = kWindowChunks * kChunkSamples;
  std::vector<SampleOutcome> buf(static_cast<std::size_t>(std::min(window, total)));
  for (long begin = 0; begin < total; begin += window) {
    const long n = std::min(window, total - begin);
    const long chunks = (n + kChunkSamples - 1) / kChunkSamples;
    arena.execute([&] {
      tbb::parallel_for(0L, chunks, [&](long k) {
        if (StopRequested()) return;
        const long first = k * kChunkSamples;
        EvaluateChunk(c, o.engine, begin + first, std::min(kChunkSamples, n - first), buf.data() + first);
      });
    });
    ThrowIfStopped();
    for (long i = 0; i < n; ++i) sink->Consume(buf[static_cast<std::size_t>(i)]);
  }
}

SweepTotals RunSweep(const SweepConfig& c, const SweepOptions& o) {
  const long total = o.samples > 0 ? o.samples : c.samples;
  InstallStopHandlers();
  // The project's one staging mechanism: the folder appears whole at Commit(), or not at all (the
  // staging folder is removed when an exception leaves this scope).
  io::StagedFolder staged(o.out_dir);
  SweepTotals t;
  {
    ResultSink sink(c, o, staged.path().string(), total);
    RunLocal(c, o, total, &sink);
    t = sink.Finish();
  }
  staged.Commit();
  return t;
}

}  // namespace quadsmc::sweep
