#include "quadsmc/io/flight_log.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "quadsmc/core/vehicle.h"
#include "quadsmc/io/csv_table.h"
#include "quadsmc/io/exact_number.h"
#include "quadsmc/io/text_file.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

int ToId(double v, const CsvRowReader& r, const std::string& field) {
  if (v != std::floor(v) || std::abs(v) > 1e9)
    throw InputError(r.path(), r.line(), field, "anchor id must be an integer");
  return static_cast<int>(v);
}

void CheckRange(double r, const std::string& path, int line, const std::string& field) {
  if (r < 0.0) throw InputError(path, line, field, "negative range " + ExactNumber(r) + " m");
}

double Median(std::vector<double> v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// "The median of the values is above `limit`", decided by counting as the rows
// stream past: the median (element n/2 of the sorted values) is above the limit
// exactly when at least n - n/2 values are. The median itself is computed only
// for the message.
class MedianAboveCheck {
 public:
  explicit MedianAboveCheck(double limit) : limit_(limit) {}
  void Add(double v, int line) {
    ++n_;
    if (v > limit_) {
      ++above_;
      if (first_line_ == 0) first_line_ = line;
    }
  }
  bool Failed() const { return n_ > 0 && above_ >= n_ - n_ / 2; }
  int first_line() const { return first_line_; }

 private:
  double limit_;
  std::size_t n_{0}, above_{0};
  int first_line_{0};
};

// Ranges in millimetres (or centimetres) show up as an implausible median.
[[noreturn]] void FailRangeMagnitude(double median, const std::string& path, int line, const std::string& field) {
  std::ostringstream s;
  s << "median range is " << median << " m (> " << kMaxPlausibleMedianRange_m
    << " m): ranges must be in metres, not millimetres";
  throw InputError(path, line, field, s.str());
}

// motors.csv: T1..T4 [N] per motor, or u1..u4 = (T [N], M_B [N m]) mapped to
// per-motor thrusts with the mixer of log.yaml (eq. 5 inverted). Each checked
// row goes to `fn`; returns whether the file gave u1..u4.
bool ForEachMotorRow(const std::string& p, const std::string& log_yaml, const LogMetadata& meta,
                     const std::function<void(const MotorCommand&)>& fn) {
  const std::vector<std::string> header = CsvHeader(p);
  const auto has_all = [&](const std::vector<std::string>& names) {
    return std::all_of(names.begin(), names.end(), [&](const std::string& n) {
      return std::find(header.begin(), header.end(), n) != header.end();
    });
  };
  const std::vector<std::string> per_motor{"t", "T1", "T2", "T3", "T4"}, inputs{"t", "u1", "u2", "u3", "u4"};
  const bool has_t = has_all(per_motor), has_u = has_all(inputs);
  if (has_t && has_u) {
    throw InputError(p, 1, "T1", "both T1..T4 and u1..u4 columns: give the motor commands one way only");
  }
  for (const char* key : {"arm_length_m", "yaw_moment_per_thrust_m"}) {
    const bool missing = std::string(key) == "arm_length_m" ? !meta.arm_length_m : !meta.yaw_moment_per_thrust_m;
    if (missing) {
      throw InputError(log_yaml, 0, key, "required with motors.csv (the mixer geometry the motor commands refer to)");
    }
  }
  // Neither set complete: let the reader name the first missing per-motor column
  // unless the file started a u1..u4 set.
  const bool use_u = has_u || (!has_t && std::find(header.begin(), header.end(), "u1") != header.end());
  CsvRowReader t(p, use_u ? inputs : per_motor, TimeOrder::kStrictlyIncreasing);
  const MotorMixer mixer(*meta.arm_length_m, *meta.yaw_moment_per_thrust_m);
  while (t.Next()) {
    const auto& r = t.row();
    MotorCommand c;
    c.t_s = r[0];
    c.line = t.line();
    const Eigen::Vector4d v(r[1], r[2], r[3], r[4]);
    if (use_u) {
      if (v[0] < 0.0) throw InputError(p, c.line, "u1", "negative total thrust " + ExactNumber(v[0]) + " N");
      c.thrust_N = mixer.ToMotorThrusts(v);
    } else {
      for (int k = 0; k < 4; ++k) {
        if (v[k] < 0.0) {
          throw InputError(p, c.line, "T" + std::to_string(k + 1), "negative motor thrust " + ExactNumber(v[k]) + " N");
        }
      }
      c.thrust_N = v;
    }
    fn(c);
  }
  return use_u;
}

// motors.csv checked, its rows kept in `out` if given.
void ReadMotors(const std::string& p, const std::string& log_yaml, const LogMetadata& meta,
                std::vector<MotorCommand>* out) {
  MedianAboveCheck magnitude(kMaxPlausibleMotorThrust_N);
  int first_line = 0;
  const bool use_u = ForEachMotorRow(p, log_yaml, meta, [&](const MotorCommand& c) {
    if (first_line == 0) first_line = c.line;
    for (int k = 0; k < 4; ++k) magnitude.Add(std::abs(c.thrust_N[k]), c.line);
    if (out != nullptr) out->push_back(c);
  });
  if (!magnitude.Failed()) return;
  // A bad file: read it again for the median of the message.
  std::vector<double> all;
  ForEachMotorRow(p, log_yaml, meta, [&](const MotorCommand& c) {
    for (int k = 0; k < 4; ++k) all.push_back(std::abs(c.thrust_N[k]));
  });
  std::ostringstream s;
  s << "median motor thrust is " << Median(std::move(all)) << " N (> " << kMaxPlausibleMotorThrust_N
    << " N): commands must be thrusts in newtons, not PWM microseconds or grams";
  throw InputError(p, first_line, use_u ? "u1" : "T1", s.str());
}

// uwb.csv: each checked row to `fn`. Rows of one time stamp are consecutive
// (time never goes back): a repeated anchor is looked for among them only.
void ForEachUwbRow(const std::string& p, const FlightLog& log, const std::function<void(const UwbRange&)>& fn) {
  CsvRowReader t(p, {"t", "anchor", "range"}, TimeOrder::kNonDecreasing);
  std::vector<UwbRange> same_time;  // the rows of the current time stamp
  while (t.Next()) {
    UwbRange u;
    u.t_s = t.row()[0];
    u.anchor = ToId(t.row()[1], t, "anchor");
    u.range_m = t.row()[2];
    u.line = t.line();
    if (log.AnchorIndex(u.anchor) < 0) {
      throw InputError(p, u.line, "anchor", "anchor id " + std::to_string(u.anchor) + " is not in anchors.yaml");
    }
    CheckRange(u.range_m, p, u.line, "range");
    if (!same_time.empty() && same_time.back().t_s != u.t_s) same_time.clear();
    for (auto prev = same_time.rbegin(); prev != same_time.rend(); ++prev) {
      if (prev->anchor == u.anchor) {
        throw InputError(p, u.line, "anchor",
                         "anchor " + std::to_string(u.anchor) + " ranged twice at t = " + ExactNumber(u.t_s) +
                             " s (line " + std::to_string(prev->line) + "): a repeated row");
      }
    }
    same_time.push_back(u);
    fn(u);
  }
}

void ReadUwb(const std::string& p, FlightLog& log, bool keep) {
  MedianAboveCheck magnitude(kMaxPlausibleMedianRange_m);
  if (keep) log.uwb.reserve(CsvRowCountBound(p, 3));
  ForEachUwbRow(p, log, [&](const UwbRange& u) {
    magnitude.Add(u.range_m, u.line);
    if (keep) log.uwb.push_back(u);
  });
  if (!magnitude.Failed()) return;
  std::vector<double> ranges;
  ForEachUwbRow(p, log, [&](const UwbRange& u) { ranges.push_back(u.range_m); });
  FailRangeMagnitude(Median(std::move(ranges)), p, magnitude.first_line(), "range");
}

void ReadImu(const std::string& p, FlightLog& log, bool keep) {
  CsvRowReader t(p, {"t", "gx", "gy", "gz", "ax", "ay", "az"}, TimeOrder::kStrictlyIncreasing);
  if (keep) log.imu.reserve(CsvRowCountBound(p, 7));
  while (t.Next()) {
    if (!keep) continue;
    const auto& r = t.row();
    ImuSample s;
    s.t_s = r[0];
    s.w_m_B = {r[1], r[2], r[3]};
    s.a_m_B = {r[4], r[5], r[6]};
    log.imu.push_back(s);
  }
}

void ReadTruth(const std::string& p, FlightLog& log, bool keep) {
  CsvRowReader t(p, {"t", "x", "y", "z", "qw", "qx", "qy", "qz"}, TimeOrder::kStrictlyIncreasing);
  std::vector<TruthPose> truth;
  if (keep) truth.reserve(CsvRowCountBound(p, 8));
  while (t.Next()) {
    const auto& r = t.row();
    TruthPose pose;
    pose.t_s = r[0];
    pose.p_WB = {r[1], r[2], r[3]};
    Eigen::Quaterniond q(r[4], r[5], r[6], r[7]);
    const double n = q.norm();
    if (std::abs(n - 1.0) > kQuaternionNormTol) {
      std::ostringstream s;
      s << "quaternion norm is " << n << ", expected a unit quaternion (|q| - 1 within " << kQuaternionNormTol << ")";
      throw InputError(p, t.line(), "qw", s.str());
    }
    pose.q_WB = q.normalized();
    if (keep) truth.push_back(pose);
  }
  if (keep) log.truth = std::move(truth);
}

// anchor_ranges.csv: each checked row to `fn`.
void ForEachAnchorRangeRow(const std::string& p, const FlightLog& log,
                           const std::function<void(const AnchorRange&, int line)>& fn) {
  CsvRowReader t(p, {"t", "a", "b", "range"}, TimeOrder::kNonDecreasing);
  while (t.Next()) {
    AnchorRange x;
    x.t_s = t.row()[0];
    x.a = ToId(t.row()[1], t, "a");
    x.b = ToId(t.row()[2], t, "b");
    x.range_m = t.row()[3];
    for (const auto& [id, field] : {std::pair{x.a, "a"}, std::pair{x.b, "b"}}) {
      if (log.AnchorIndex(id) < 0) {
        throw InputError(p, t.line(), field, "anchor id " + std::to_string(id) + " is not in anchors.yaml");
      }
    }
    if (x.a == x.b) throw InputError(p, t.line(), "b", "an anchor-to-anchor range needs two different anchors");
    CheckRange(x.range_m, p, t.line(), "range");
    fn(x, t.line());
  }
}

void ReadAnchorRanges(const std::string& p, FlightLog& log, bool keep) {
  MedianAboveCheck magnitude(kMaxPlausibleMedianRange_m);
  std::vector<AnchorRange> ar;
  ForEachAnchorRangeRow(p, log, [&](const AnchorRange& x, int line) {
    magnitude.Add(x.range_m, line);
    if (keep) ar.push_back(x);
  });
  if (magnitude.Failed()) {
    std::vector<double> ranges;
    ForEachAnchorRangeRow(p, log, [&](const AnchorRange& x, int) { ranges.push_back(x.range_m); });
    FailRangeMagnitude(Median(std::move(ranges)), p, magnitude.first_line(), "range");
  }
  if (keep) log.anchor_ranges = std::move(ar);
}

LogMetadata ReadLogYaml(const std::string& path) {
  LogMetadata m;
  const YAML::Node root = LoadYamlFile(path);
  YamlMap map(root, path, "");
  m.tag_offset_B_m = map.GetVec3("tag_offset_B", Eigen::Vector3d::Zero());
  m.gravity_mps2 = map.GetPositive("gravity", 9.81);
  if (m.gravity_mps2 < 9.7 || m.gravity_mps2 > 9.9)
    map.Fail("gravity", "implausible local gravity (expected 9.7..9.9 m/s^2)");
  if (map.Has("arm_length_m")) m.arm_length_m = map.GetPositive("arm_length_m");
  if (map.Has("yaw_moment_per_thrust_m")) m.yaw_moment_per_thrust_m = map.GetPositive("yaw_moment_per_thrust_m");
  // log.yaml may carry free-form notes; keep scalars as text.
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string k = it->first.as<std::string>();
    if (k == "tag_offset_B" || k == "gravity" || k == "arm_length_m" || k == "yaw_moment_per_thrust_m") continue;
    if (it->second.IsScalar()) {
      m.notes[k] = it->second.Scalar();
    } else {
      YAML::Emitter e;
      e << YAML::Flow << it->second;
      m.notes[k] = e.c_str();
    }
  }
  return m;
}

std::ofstream OpenForWrite(const fs::path& p) {
  std::ofstream out(p);
  if (!out) throw std::runtime_error("cannot write " + p.string());
  return out;
}

void CloseChecked(std::ofstream& out, const fs::path& p) {
  out.close();
  if (!out) throw std::runtime_error("error while writing " + p.string());
}

}  // namespace

int FlightLog::AnchorIndex(int id) const {
  for (std::size_t i = 0; i < anchors.size(); ++i) {
    if (anchors[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

std::vector<AnchorPrior> ReadAnchorsYaml(const std::string& path) {
  const YAML::Node root = LoadYamlFile(path);
  YamlMap map(root, path, "");
  const YAML::Node seq = map.GetSequence("anchors");
  map.Finish();
  std::vector<AnchorPrior> out;
  std::set<int> ids;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    YamlMap a(seq[i], path, "anchors[" + std::to_string(i) + "]");
    AnchorPrior p;
    p.id = a.GetInt("id");
    p.p_WA = a.GetVec3("position");
    p.sigma_m = a.GetNonNegative("sigma", 0.0);
    a.Finish();
    if (!ids.insert(p.id).second) a.Fail("id", "duplicate anchor id " + std::to_string(p.id));
    out.push_back(p);
  }
  if (out.empty()) map.Fail("anchors", "no anchors listed");
  return out;
}

FlightLog ReadFlightLog(const std::string& folder) { return ReadFlightLog(folder, FlightLogParts{}); }

FlightLog ReadFlightLog(const std::string& folder, const FlightLogParts& keep) {
  FlightLog log;
  log.folder = folder;
  const fs::path dir(folder);
  if (!IsDirectory(dir)) throw InputError(folder, 0, "", "not a folder");
  const auto has = [&](const char* name) { return PathExists(dir / name); };
  const auto path = [&](const char* name) { return (dir / name).string(); };
  if (!has("imu.csv") && !has("uwb.csv")) {
    throw InputError(folder, 0, "", "flight-log folder holds neither imu.csv nor uwb.csv");
  }

  if (has("log.yaml")) log.meta = ReadLogYaml(path("log.yaml"));
  if (has("anchors.yaml")) log.anchors = ReadAnchorsYaml(path("anchors.yaml"));
  if (has("imu.csv")) ReadImu(path("imu.csv"), log, keep.imu);
  if (has("uwb.csv")) {
    if (log.anchors.empty()) throw InputError(path("anchors.yaml"), 0, "", "missing: uwb.csv needs anchors.yaml");
    ReadUwb(path("uwb.csv"), log, keep.uwb);
  }
  if (has("truth.csv")) ReadTruth(path("truth.csv"), log, keep.truth);
  if (has("anchor_ranges.csv")) ReadAnchorRanges(path("anchor_ranges.csv"), log, keep.anchor_ranges);
  if (has("motors.csv")) {
    std::vector<MotorCommand> motors;
    if (keep.motors) motors.reserve(CsvRowCountBound(path("motors.csv"), 5));
    ReadMotors(path("motors.csv"), path("log.yaml"), log.meta, keep.motors ? &motors : nullptr);
    if (keep.motors) log.motors = std::move(motors);
  }
  return log;
}

std::string ImuCsvRow(const ImuSample& s) {
  std::ostringstream out;
  out << ExactNumber(s.t_s) << ',' << ExactNumber(s.w_m_B.x()) << ',' << ExactNumber(s.w_m_B.y()) << ','
      << ExactNumber(s.w_m_B.z()) << ',' << ExactNumber(s.a_m_B.x()) << ',' << ExactNumber(s.a_m_B.y()) << ','
      << ExactNumber(s.a_m_B.z()) << '\n';
  return out.str();
}

std::string UwbCsvRow(const UwbRange& u) {
  std::ostringstream out;
  out << ExactNumber(u.t_s) << ',' << u.anchor << ',' << ExactNumber(u.range_m) << '\n';
  return out.str();
}

std::string TruthCsvRow(const TruthPose& x) {
  std::ostringstream out;
  out << ExactNumber(x.t_s) << ',' << ExactNumber(x.p_WB.x()) << ',' << ExactNumber(x.p_WB.y()) << ','
      << ExactNumber(x.p_WB.z()) << ',' << ExactNumber(x.q_WB.w()) << ',' << ExactNumber(x.q_WB.x()) << ','
      << ExactNumber(x.q_WB.y()) << ',' << ExactNumber(x.q_WB.z()) << '\n';
  return out.str();
}

std::string MotorsCsvRow(const MotorCommand& c) {
  std::ostringstream out;
  out << ExactNumber(c.t_s);
  for (int k = 0; k < 4; ++k) out << ',' << ExactNumber(c.thrust_N[k]);
  out << '\n';
  return out.str();
}

std::string AnchorsYamlText(const std::vector<AnchorPrior>& anchors) {
  std::ostringstream out;
  out << "# prior anchor positions [m] in W, 1-sigma [m] per axis\nanchors:\n";
  for (const auto& a : anchors) {
    out << "  - {id: " << a.id << ", position: [" << ExactNumber(a.p_WA.x()) << ", " << ExactNumber(a.p_WA.y()) << ", "
        << ExactNumber(a.p_WA.z()) << "], sigma: " << ExactNumber(a.sigma_m) << "}\n";
  }
  return out.str();
}

std::string LogYamlText(const LogMetadata& meta) {
  std::ostringstream out;
  out << "# flight-log metadata (format: docs/calibration.md)\n";
  out << "tag_offset_B: [" << ExactNumber(meta.tag_offset_B_m.x()) << ", " << ExactNumber(meta.tag_offset_B_m.y())
      << ", " << ExactNumber(meta.tag_offset_B_m.z()) << "]   # [m] UWB tag in B\n";
  out << "gravity: " << ExactNumber(meta.gravity_mps2) << "   # [m/s^2]\n";
  if (meta.arm_length_m) out << "arm_length_m: " << ExactNumber(*meta.arm_length_m) << "   # [m] mixer of motors.csv\n";
  if (meta.yaw_moment_per_thrust_m) {
    out << "yaw_moment_per_thrust_m: " << ExactNumber(*meta.yaw_moment_per_thrust_m) << "   # [m] Q_i = k_Q T_i\n";
  }
  for (const auto& [k, v] : meta.notes) {
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << k << YAML::Value << v << YAML::EndMap;
    out << e.c_str() << '\n';
  }
  return out.str();
}

void WriteFlightLog(const FlightLog& log, const std::string& folder) {
  const fs::path dir(folder);
  fs::create_directories(dir);
  if (!log.imu.empty()) {
    const fs::path p = dir / "imu.csv";
    auto out = OpenForWrite(p);
    out << kImuCsvHeader;
    for (const auto& s : log.imu) out << ImuCsvRow(s);
    CloseChecked(out, p);
  }
  if (!log.uwb.empty()) {
    const fs::path p = dir / "uwb.csv";
    auto out = OpenForWrite(p);
    out << kUwbCsvHeader;
    for (const auto& u : log.uwb) out << UwbCsvRow(u);
    CloseChecked(out, p);
  }
  if (!log.anchors.empty()) {
    const fs::path p = dir / "anchors.yaml";
    auto out = OpenForWrite(p);
    out << AnchorsYamlText(log.anchors);
    CloseChecked(out, p);
  }
  if (log.truth && !log.truth->empty()) {
    const fs::path p = dir / "truth.csv";
    auto out = OpenForWrite(p);
    out << kTruthCsvHeader;
    for (const auto& x : *log.truth) out << TruthCsvRow(x);
    CloseChecked(out, p);
  }
  if (log.anchor_ranges && !log.anchor_ranges->empty()) {
    const fs::path p = dir / "anchor_ranges.csv";
    auto out = OpenForWrite(p);
    out << "t,a,b,range\n";
    for (const auto& x : *log.anchor_ranges)
      out << ExactNumber(x.t_s) << ',' << x.a << ',' << x.b << ',' << ExactNumber(x.range_m) << '\n';
    CloseChecked(out, p);
  }
  if (log.motors && !log.motors->empty()) {
    const fs::path p = dir / "motors.csv";
    auto out = OpenForWrite(p);
    out << kMotorsCsvHeader;
    for (const auto& c : *log.motors) out << MotorsCsvRow(c);
    CloseChecked(out, p);
  }
  {
    const fs::path p = dir / "log.yaml";
    auto out = OpenForWrite(p);
    out << LogYamlText(log.meta);
    CloseChecked(out, p);
  }
}

}  // namespace quadsmc::io
