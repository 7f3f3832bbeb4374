// The Python module: the library's simulate, tune, calibrate and export functions (not the CLI).
// Scenarios, gains and configs are file paths, built-in names or dicts parsed by the same strict
// readers; io::InputError becomes quadsmc.InputError (a ValueError with file, line and field).
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <unistd.h>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "convert.h"
#include "apps/calibrate_run.h"
#include "quadsmc/core/estimated_simulation.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/firmware/exporter.h"
#include "quadsmc/io/embedded_data.h"
#include "quadsmc/io/gains_io.h"
#include "quadsmc/io/input_error.h"
#include "quadsmc/io/results_io.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/sweep/sweep.h"
#include "quadsmc/sweep/sweep_config.h"
#include "quadsmc/tuning/report.h"
#include "quadsmc/tuning/tuner.h"
#include "quadsmc/tuning/tuning_config.h"

namespace quadsmc::python {

namespace {

namespace fs = std::filesystem;

// What errors name when the input was a Python dict rather than a file.
constexpr const char* kDictSource = "<dict>";

// Runs `f`; an InputError about the dict itself loses its line (a dict has no lines: a line would
// point into our own rendering of it). Errors about files the dict names keep theirs.
template <class F>
auto FromDict(F&& f) {
  try {
    return f();
  } catch (const io::InputError& e) {
    if (e.file() != kDictSource || e.line() == 0) throw;
    const std::string what = e.what();
    const std::string prefix = std::string(kDictSource) + ":" + std::to_string(e.line()) + ": ";
    std::string rest = what.substr(prefix.size());
    if (!e.field().empty()) rest = rest.substr(std::string("field '" + e.field() + "': ").size());
    throw io::InputError(kDictSource, 0, e.field(), rest);
  }
}

std::string PathOrName(py::handle obj, const char* what) {
  if (py::isinstance<py::str>(obj)) return obj.cast<std::string>();
  if (py::hasattr(obj, "__fspath__")) return py::str(obj.attr("__fspath__")()).cast<std::string>();
  throw py::type_error(std::string(what) + " must be a file path, a built-in name or a dict");
}

bool IsDict(py::handle obj) { return py::isinstance<py::dict>(obj); }

Scenario LoadScenario(py::handle obj) {
  if (IsDict(obj)) {
    const YAML::Node node = ToYaml(obj);
    return FromDict([&] { return io::ParseScenario(node, kDictSource, fs::current_path().string()); });
  }
  return io::ReadScenario(PathOrName(obj, "scenario"));
}

ControllerGains LoadGains(py::handle obj) {
  if (IsDict(obj)) {
    const YAML::Node node = ToYaml(obj);
    return FromDict([&] { return io::ParseGains(node, kDictSource, "").gains; });
  }
  return io::ReadGainsFile(PathOrName(obj, "gains")).gains;
}

tuning::TuningConfig LoadTuningConfig(py::handle obj) {
  if (obj.is_none()) return tuning::ReadTuningConfig("");
  if (IsDict(obj)) {
    // The tuning parser reads text (its hash names the config in the outputs): render the dict.
    const std::string text = YamlText(ToYaml(obj));
    return FromDict([&] { return tuning::ParseTuningConfig(text, kDictSource, fs::current_path().string()); });
  }
  return tuning::ReadTuningConfig(PathOrName(obj, "config"));
}

// log rows -> {column: ndarray}; vectors become (N, 3) or (N, 4) arrays.
py::dict LogArrays(const std::vector<LogRow>& log) {
  const py::ssize_t n = static_cast<py::ssize_t>(log.size());
  py::dict out;
  auto scalar = [&](const char* name, auto get) {
    py::array_t<double> a(n);
    auto m = a.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) m(i) = get(log[i]);
    out[name] = a;
  };
  auto vec = [&](const char* name, int cols, auto get) {
    py::array_t<double> a({n, static_cast<py::ssize_t>(cols)});
    auto m = a.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i) {
      const auto v = get(log[i]);
      for (int c = 0; c < cols; ++c) m(i, c) = v[c];
    }
    out[name] = a;
  };
  scalar("t", [](const LogRow& r) { return r.t_s; });
  vec("p_WB", 3, [](const LogRow& r) { return r.p_WB; });
  vec("p_d", 3, [](const LogRow& r) { return r.p_WD; });
  vec("v_WB_W", 3, [](const LogRow& r) { return r.v_WB_W; });
  vec("e_p", 3, [](const LogRow& r) { return r.e_p_W; });
  vec("e_R", 3, [](const LogRow& r) { return r.e_R_B; });
  vec("e_w", 3, [](const LogRow& r) { return r.e_w_B; });
  vec("smc_s_outer_mps", 3, [](const LogRow& r) { return r.smc_s_outer_mps; });
  vec("smc_s_inner_radps", 3, [](const LogRow& r) { return r.smc_s_inner_radps; });
  vec("q_WB", 4, [](const LogRow& r) { return r.q_WB; });
  vec("u", 4, [](const LogRow& r) { return r.u; });
  vec("motor_thrusts_N", 4, [](const LogRow& r) { return r.motor_thrusts_N; });
  vec("motor_commands_N", 4, [](const LogRow& r) { return r.motor_commands_N; });
  scalar("tilt_rad", [](const LogRow& r) { return r.tilt_rad; });
  py::array_t<bool> sat(n);
  auto ms = sat.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) ms(i) = log[i].saturated;
  out["saturated"] = sat;
  return out;
}

py::dict Simulate(py::handle scenario, py::handle gains, double log_rate_hz) {
  if (!(log_rate_hz > 0.0)) throw py::value_error("log_rate_hz must be positive");
  Scenario sc = LoadScenario(scenario);
  if (!gains.is_none()) sc.gains = LoadGains(gains);
  if (const std::string problem = ValidateScenario(sc); !problem.empty()) {
    const auto colon = problem.find(':');
    const std::string source = gains.is_none() ? (IsDict(scenario) ? kDictSource : PathOrName(scenario, "scenario"))
                                               : (IsDict(gains) ? kDictSource : PathOrName(gains, "gains"));
    throw io::InputError(source, 0, problem.substr(0, colon),
                         colon == std::string::npos ? problem : problem.substr(colon + 2));
  }
  SimulationOptions so;
  so.record_log = true;
  so.log_rate_hz = log_rate_hz;
  SimulationResult r;
  {
    py::gil_scoped_release release;
    r = sc.state == StateSource::kEstimated ? SimulateEstimated(sc, so, nullptr, true) : Simulate(sc, so);
  }
  py::dict out;
  out["scenario"] = sc.name;
  out["controller"] = io::ControllerName(sc.gains);
  out["metrics"] = FromJson(io::MetricsToJson(r));
  out["log"] = LogArrays(r.log);
  out["diverged"] = r.diverged;
  out["diverged_at_s"] = r.diverged ? py::object(py::float_(r.diverged_at_s)) : py::object(py::none());
  out["divergence_reason"] = r.divergence_reason;
  return out;
}

// Runs the tuner on a worker thread while the calling thread, holding the GIL only between waits,
// calls the Python progress callback and checks for signals: Ctrl-C (KeyboardInterrupt) sets the
// tuner's stop flag, which ends the search with the best point so far. With a callback, each report
// waits until the callback has run, so a stop it requests takes effect before the next evaluation.
struct TuneBridge {
  std::mutex m;
  std::condition_variable cv;
  bool done{false};
  bool has_report{false};
  int evaluations{0};
  double best_cost{0.0}, elapsed_s{0.0};
  std::atomic<bool> stop{false};
};

// The search's progress callback (on the worker thread): hands the report to the Python thread and waits for it.
void ReportThroughBridge(TuneBridge& bridge, int evals, double best, double elapsed) {
  std::unique_lock<std::mutex> lock(bridge.m);
  bridge.evaluations = evals;
  bridge.best_cost = best;
  bridge.elapsed_s = elapsed;
  bridge.has_report = true;
  bridge.cv.notify_all();
  bridge.cv.wait(lock, [&] { return !bridge.has_report; });
}

// What the Python thread saw while the search ran: a Ctrl-C, or an exception of the callback to raise afterwards.
struct PythonSideEvents {
  bool interrupted_by_user{false};
  std::optional<py::error_already_set> callback_error;
};

// Calls the Python callback for a report; False (or an exception) from it asks the search to stop.
void CallProgress(const py::object& progress, TuneBridge& bridge, int evals, double best, double elapsed,
                  PythonSideEvents* events) {
  if (bridge.stop.load()) return;
  try {
    const py::object keep_going = progress(evals, best, elapsed);
    if (!keep_going.is_none() && !keep_going.cast<bool>()) bridge.stop.store(true);
  } catch (py::error_already_set& e) {
    if (e.matches(PyExc_KeyboardInterrupt)) {
      events->interrupted_by_user = true;
    } else {
      events->callback_error.emplace(std::move(e));
    }
    bridge.stop.store(true);
  }
}

// On the Python thread, until the worker is done: relays each report to `progress` and watches for signals (the
// GIL released while waiting).
PythonSideEvents ServeBridge(TuneBridge& bridge, const py::object& progress) {
  PythonSideEvents events;
  for (;;) {
    bool report = false, done = false;
    int evals = 0;
    double best = 0.0, elapsed = 0.0;
    {
      py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(bridge.m);
      bridge.cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return bridge.done || bridge.has_report; });
      report = bridge.has_report;
      done = bridge.done;
      evals = bridge.evaluations;
      best = bridge.best_cost;
      elapsed = bridge.elapsed_s;
    }
    if (report) {
      CallProgress(progress, bridge, evals, best, elapsed, &events);
      std::lock_guard<std::mutex> lock(bridge.m);
      bridge.has_report = false;
      bridge.cv.notify_all();
    }
    if (PyErr_CheckSignals() != 0) {
      if (PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
        PyErr_Clear();
        events.interrupted_by_user = true;
      } else {
        events.callback_error.emplace();  // takes the pending exception
      }
      bridge.stop.store(true);
    }
    if (done) break;
  }
  return events;
}

// The dict tune() returns; writes the outputs into `out` first when one is given.
py::dict TuneResult(const tuning::TuningOutcome& o, const std::string& out, bool interrupted_by_user) {
  std::string plot_note;
  if (!out.empty()) {
    py::gil_scoped_release release;
    plot_note = tuning::WriteTuningOutputs(o, out);
  }
  const std::string gains_text = tuning::GainsFileText(o);
  py::dict result;
  result["gains"] = FromYaml(YAML::Load(gains_text));
  result["gains_yaml"] = gains_text;
  result["summary"] = FromJson(tuning::SummaryJson(o));
  result["verdict"] = o.verdict;
  result["evaluations"] = o.smc.search.evaluations;
  result["interrupted"] = o.smc.search.interrupted || interrupted_by_user;
  result["interrupted_by_user"] = interrupted_by_user;
  result["out"] = out.empty() ? py::object(py::none()) : py::object(py::str(out));
  result["note"] = plot_note;
  return result;
}

py::dict Tune(py::handle config_obj, const py::object& out_dir, int threads, const py::object& progress, bool resume) {
  const tuning::TuningConfig config = LoadTuningConfig(config_obj);
  std::string out;
  if (!out_dir.is_none()) out = PathOrName(out_dir, "out");
  if (resume && out.empty()) throw py::value_error("resume=True needs out= (the history file lives there)");
  if (threads < -1) throw py::value_error("threads must be >= 0 (0: all cores), or -1 for the config's value");

  TuneBridge bridge;
  tuning::TuningRunOptions run;
  run.threads = threads;
  run.stop = &bridge.stop;
  run.resume = resume;
  if (!out.empty()) run.history_path = (fs::path(out) / "history.txt").string();
  if (!progress.is_none()) {
    run.progress = [&bridge](int evals, double best, double elapsed) {
      ReportThroughBridge(bridge, evals, best, elapsed);
    };
  }

  std::optional<tuning::TuningOutcome> outcome;
  std::exception_ptr error;
  std::thread worker([&] {
    try {
      outcome.emplace(tuning::RunTuning(config, run));
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(bridge.m);
    bridge.done = true;
    bridge.cv.notify_all();
  });
  PythonSideEvents events = ServeBridge(bridge, progress);
  {
    py::gil_scoped_release release;
    worker.join();
  }
  if (events.callback_error) throw std::move(*events.callback_error);
  if (error) std::rethrow_exception(error);
  return TuneResult(*outcome, out, events.interrupted_by_user);
}

py::dict Calibrate(py::handle log_dir, py::handle out_path, const std::string& method, const py::object& report) {
  apps::CalibrateOptions o;
  o.log_dir = PathOrName(log_dir, "log_dir");
  o.out_path = PathOrName(out_path, "out");
  o.method = method;
  if (!report.is_none()) o.report_path = PathOrName(report, "report");
  apps::CalibrateSummary s;
  {
    py::gil_scoped_release release;
    s = apps::RunCalibrate(o);
  }
  py::dict result;
  result["method"] = s.method;
  result["out"] = s.out_path;
  result["report"] = s.report_path;
  result["warnings"] = s.warnings;
  result["calibration"] = FromYaml(YAML::LoadFile(s.out_path));
  return result;
}

// A dict of gains goes to the exporter as a temporary file (the exporter reads its provenance and
// validation sections from the file); errors about that file name the dict.
class TempGainsFile {
 public:
  explicit TempGainsFile(const std::string& text) {
    char tmpl[] = "/tmp/quadsmc_gains_XXXXXX";
    const int fd = mkstemp(tmpl);
    if (fd < 0) throw std::runtime_error("cannot create a temporary gains file");
    close(fd);
    path_ = tmpl;
    std::ofstream(path_) << text;
  }
  ~TempGainsFile() {
    std::error_code ec;
    fs::remove(path_, ec);
  }
  TempGainsFile(const TempGainsFile&) = delete;
  TempGainsFile& operator=(const TempGainsFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

py::dict Export(py::handle gains, const py::object& out_dir, const py::object& calibration, const py::object& vehicle,
                const py::object& estimation, bool force) {
  firmware::ExportOptions o;
  std::optional<TempGainsFile> temp;
  if (IsDict(gains)) {
    temp.emplace(YamlText(ToYaml(gains)));
    o.gains = temp->path();
  } else {
    o.gains = PathOrName(gains, "gains");
  }
  if (!calibration.is_none()) o.calibration = PathOrName(calibration, "calibration");
  if (!vehicle.is_none()) o.vehicle = PathOrName(vehicle, "vehicle");
  if (!estimation.is_none()) o.estimation = PathOrName(estimation, "estimation");
  o.force = force;
  if (!out_dir.is_none()) o.out_dir = PathOrName(out_dir, "out");
  firmware::ExportResult r;
  try {
    py::gil_scoped_release release;
    r = firmware::BuildExport(o);
    if (!o.out_dir.empty()) firmware::WriteFolderAtomically(o.out_dir, r.files);
  } catch (const io::InputError& e) {
    if (!temp || e.file() != temp->path()) throw;
    const std::string what = e.what();
    std::string rest = what.substr(what.find(": ") + 2);
    if (!e.field().empty()) rest = rest.substr(std::string("field '" + e.field() + "': ").size());
    throw io::InputError(kDictSource, 0, e.field(), rest);
  }
  py::dict result;
  result["files"] = r.files;
  result["passed"] = r.report.passed();
  result["summary"] = r.report.Summary();
  result["scenarios"] = r.report.scenario_sources;
  result["values_crc32"] = r.values_crc32;
  result["out"] = o.out_dir.empty() ? py::object(py::none()) : py::object(py::str(o.out_dir));
  return result;
}

sweep::SweepConfig LoadSweepConfig(py::handle obj) {
  if (obj.is_none()) return sweep::ReadSweepConfig("default");
  if (IsDict(obj)) {
    const YAML::Node node = ToYaml(obj);
    return FromDict([&] { return sweep::ParseSweepConfig(node, kDictSource, fs::current_path().string()); });
  }
  return sweep::ReadSweepConfig(PathOrName(obj, "config"));
}

// A sweep in this process (threads; MPI runs go through the quadsmc program under mpirun).
py::dict Sweep(py::handle config, py::handle gains, py::handle out, long samples, int threads, bool plots) {
  sweep::SweepConfig c = LoadSweepConfig(config);
  sweep::SweepOptions o;
  if (!gains.is_none()) {
    c.gains = LoadGains(gains);
    o.gains_note = (IsDict(gains) ? std::string(kDictSource) : PathOrName(gains, "gains")) + " (" +
                   io::ControllerName(*c.gains) + ")";
  } else {
    o.gains_note = c.gains ? "from the sweep config (" + io::ControllerName(*c.gains) + ")" : "each scenario's own";
  }
  if (samples < 0) throw py::value_error("samples must be >= 1 (0: the config's count)");
  if (samples > 0) c.samples = samples;
  if (threads < 0) throw py::value_error("threads must be >= 0 (0: all cores)");
  o.out_dir = PathOrName(out, "out");
  o.samples = c.samples;
  o.threads = threads;
  o.plots = plots;
  o.progress = false;
  sweep::SweepTotals t;
  {
    py::gil_scoped_release release;
    t = sweep::RunSweep(c, o);
  }
  py::dict result;
  result["samples"] = t.samples;
  result["passed"] = t.passed;
  result["diverged"] = t.diverged;
  result["out"] = o.out_dir;
  result["summary"] = FromYaml(YAML::LoadFile((fs::path(o.out_dir) / "summary.json").string()));
  return result;
}

}  // namespace

PYBIND11_MODULE(_quadsmc, m) {
  m.doc() = "quadsmc: simulate, tune, calibrate and export an SO(3) sliding-mode quadrotor controller";
  m.attr("__version__") = QUADSMC_VERSION;

  // InputError(ValueError): the one-line "file:line: field 'name': reason", with .file, .line, .field.
  static py::handle input_error = py::exception<io::InputError>(m, "InputError", PyExc_ValueError).release();
  static py::handle export_refused =
      py::exception<firmware::ExportRefused>(m, "ExportRefused", PyExc_RuntimeError).release();
  // pybind11 takes a plain function pointer of a by-value std::exception_ptr.
  py::register_exception_translator([](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param)
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::InputError& e) {
      py::object exc = py::reinterpret_borrow<py::object>(input_error)(e.what());
      exc.attr("file") = e.file();
      exc.attr("line") = e.line();
      exc.attr("field") = e.field();
      PyErr_SetObject(input_error.ptr(), exc.ptr());
    } catch (const firmware::ExportRefused& e) {
      PyErr_SetString(export_refused.ptr(), e.what());
    }
  });

  m.def("_simulate", &Simulate, py::arg("scenario"), py::arg("gains") = py::none(), py::arg("log_rate_hz") = 100.0);
  m.def("_tune", &Tune, py::arg("config") = py::none(), py::arg("out") = py::none(), py::arg("threads") = -1,
        py::arg("progress") = py::none(), py::arg("resume") = false);
  m.def("_calibrate", &Calibrate, py::arg("log_dir"), py::arg("out"), py::arg("method") = "auto",
        py::arg("report") = py::none());
  m.def("_export", &Export, py::arg("gains"), py::arg("out") = py::none(), py::arg("calibration") = py::none(),
        py::arg("vehicle") = py::none(), py::arg("estimation") = py::none(), py::arg("force") = false);
  m.def("_sweep", &Sweep, py::arg("config") = py::none(), py::arg("gains") = py::none(), py::arg("out"),
        py::arg("samples") = 0, py::arg("threads") = 0, py::arg("plots") = false);
  m.def(
      "builtin_names", [](const std::string& kind) { return io::EmbeddedNames(kind); }, py::arg("kind"),
      "Built-in names of one kind: 'scenarios', 'gains', 'vehicles' or 'tuning'.");
  m.def(
      "to_yaml", [](py::handle obj) { return YamlText(ToYaml(obj)); }, py::arg("obj"),
      "The YAML text a dict stands for (what the strict readers parse).");
}

}  // namespace quadsmc::python
