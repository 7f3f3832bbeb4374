// Malformed inputs through the real `quadsmc` binary, one table per kind of input
// file: every row is a mistake a user or a logger makes (an empty file, a BOM-less
// but wrong number, a key given twice, a repeated time stamp, a folder where a file
// belongs...). Each must give exit code 2, one line `file:line: field 'name': reason`
// naming the file and (when one field is wrong) the field, and no output at all.
// The rows that a user expects to work (CRLF line ends, a UTF-8 byte-order mark) are
// checked to be accepted by the readers in tests/io/text_file_test.cc.
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/common/file_contents.h"

namespace {

namespace fs = std::filesystem;

const fs::path& TempRoot() {
  static const fs::path root = fs::path(testing::TempDir()) / ("quadsmc_malformed_" + std::to_string(::getpid()));
  return root;
}

class RemoveTempRoot : public testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(TempRoot(), ec);
  }
};
testing::Environment* const kRemoveTempRoot = testing::AddGlobalTestEnvironment(new RemoveTempRoot);

std::string Source(const std::string& rel) { return quadsmc::test::FileBytes(fs::path(QUADSMC_SOURCE_DIR) / rel); }

// Text edits that fail the test when the text to change is not there (a table row
// that silently stopped testing anything).
std::string Replace(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) {
    ADD_FAILURE() << "'" << from << "' not in the base text";
    return text;
  }
  return text.substr(0, at) + to + text.substr(at + from.size());
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

std::string Head(const std::string& text, std::size_t n) {
  auto l = Lines(text);
  l.resize(std::min(n, l.size()));
  return Join(l);
}

// Cell `col` of line `row` (0 = header) set to `value`.
std::string SetCell(const std::string& text, std::size_t row, std::size_t col, const std::string& value) {
  auto l = Lines(text);
  std::vector<std::string> cells;
  std::istringstream in(l.at(row));
  for (std::string c; std::getline(in, c, ',');) cells.push_back(c);
  cells.at(col) = value;
  std::string joined;
  for (std::size_t i = 0; i < cells.size(); ++i) joined += (i ? "," : "") + cells[i];
  l[row] = joined;
  return Join(l);
}

std::string DuplicateLine(const std::string& text, std::size_t row) {
  auto l = Lines(text);
  l.insert(l.begin() + static_cast<std::ptrdiff_t>(row), l.at(row));
  return Join(l);
}

std::string SwapLines(const std::string& text, std::size_t a, std::size_t b) {
  auto l = Lines(text);
  std::swap(l.at(a), l.at(b));
  return Join(l);
}

std::string DropLastCell(const std::string& text, std::size_t row) {
  auto l = Lines(text);
  l.at(row) = l.at(row).substr(0, l.at(row).rfind(','));
  return Join(l);
}

// Every line without its last cell: the last column is gone.
std::string DropLastColumn(const std::string& text) {
  auto l = Lines(text);
  for (auto& s : l) s = s.substr(0, s.rfind(','));
  return Join(l);
}

// One row of a table: the files of the case folder (relative path -> bytes; the
// value kFolder makes a folder there), the command (each '@' is the case folder),
// and what the one line must name.
constexpr const char* kFolder = "<folder>";
struct Row {
  std::string name;
  std::map<std::string, std::string> files;
  std::string file;   // the file the message must name (relative to the case folder)
  std::string field;  // the field it must name; "" when the file as a whole is wrong
};

std::string Expand(const std::string& pattern, const fs::path& dir) {
  std::string out;
  for (const char c : pattern) out += c == '@' ? dir.string() : std::string(1, c);
  return out;
}

// Runs `command` (a pattern) on every row and checks the contract.
void ExpectBadInput(const std::string& table, const std::string& command, const std::vector<Row>& rows) {
  for (const Row& row : rows) {
    SCOPED_TRACE(table + " / " + row.name);
    const fs::path dir = TempRoot() / table / row.name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const auto& [rel, bytes] : row.files) {
      fs::create_directories((dir / rel).parent_path());
      if (bytes == kFolder) {
        fs::create_directories(dir / rel);
      } else {
        std::ofstream(dir / rel, std::ios::binary) << bytes;
      }
    }
    const fs::path err_file = TempRoot() / table / (row.name + ".err");
    const std::string cmd =
        std::string(QUADSMC_BIN) + " " + Expand(command, dir) + " >/dev/null 2>" + err_file.string();
    const int status = std::system(cmd.c_str());
    const std::string err = quadsmc::test::FileBytes(err_file);
    EXPECT_EQ(WEXITSTATUS(status), 2) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    // A message of a few hundred characters at most, whatever the file held.
    EXPECT_LT(err.size(), 600u) << err.substr(0, 600);
    EXPECT_EQ(err.rfind((dir / row.file).string(), 0), 0u) << err;
    if (!row.field.empty()) {
      EXPECT_NE(err.find("field '" + row.field + "'"), std::string::npos) << err;
    }
    // No output of any kind: no folder, no staging folder, no temporary file.
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      const std::string rel = fs::relative(e.path(), dir).string();
      const bool input = std::any_of(row.files.begin(), row.files.end(), [&](const auto& f) {
        return rel == f.first || rel.rfind(f.first + "/", 0) == 0 || f.first.rfind(rel + "/", 0) == 0;
      });
      EXPECT_TRUE(input) << "written on bad input: " << rel;
    }
  }
}

// The mistakes every YAML input can hold, made from a valid `base` text of it.
std::vector<Row> YamlRows(const std::string& f, const std::string& base, const std::string& first_key) {
  std::string key_line;
  for (const auto& l : Lines(base)) {
    if (l.rfind(first_key + ":", 0) == 0) key_line = l;
  }
  EXPECT_FALSE(key_line.empty()) << first_key;
  return {
      {"empty", {{f, ""}}, f, ""},
      {"only_comments", {{f, "# nothing here\n\n"}}, f, ""},
      {"a_list", {{f, "- 1\n- 2\n"}}, f, "<root>"},
      {"a_scalar", {{f, "hello\n"}}, f, "<root>"},
      {"binary", {{f, std::string("\x00\x01\x02\xff\xfe", 5)}}, f, ""},
      {"utf16",
       {{f, std::string("\xff\xfe"
                        "a\0:\0 \0"
                        "1\0",
                        10)}},
       f,
       ""},
      {"tab_indent", {{f, base + "extra:\n\tvalue: 1\n"}}, f, ""},
      {"unknown_key", {{f, base + "\nfrobnicate: 1\n"}}, f, "frobnicate"},
      {"duplicate_key", {{f, base + "\n" + key_line + "\n"}}, f, first_key},
      {"map_as_key", {{f, base + "\n? [a, b]\n: 1\n"}}, f, ""},
      {"truncated", {{f, base + "\nlate: [1, 2\n"}}, f, ""},
      {"long_line", {{f, base + "\n" + std::string(2'000'000, 'x') + ": 1\n"}}, f, ""},
      {"deep_nesting", {{f, "a: " + std::string(20000, '[') + std::string(20000, ']') + "\n"}}, f, ""},
      {"a_folder", {{f, kFolder}}, f, ""},
  };
}

std::vector<Row> NumberRows(const std::string& f, const std::string& base, const std::string& entry,
                            const std::string& key, const std::string& field, const std::vector<std::string>& values) {
  std::vector<Row> rows;
  for (const std::string& v : values) {
    std::string name = key + "=" + v;
    std::replace_if(
        name.begin(), name.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
    rows.push_back({name, {{f, Replace(base, entry, key + ": " + v)}}, f, field});
  }
  return rows;
}

std::vector<Row> Concat(std::vector<Row> a, const std::vector<Row>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Not finite, not decimal, not a number, not a scalar.
const std::vector<std::string> kNotANumber = {".nan",  ".inf", "-.inf", "1e400", "0x10",
                                              "0x1p3", "two",  "''",    "[1]",   "{a: 1}"};

TEST(MalformedInput, ScenarioFile) {
  const std::string base = Replace(Source("data/scenarios/circle.yaml"), "duration_s: 20", "duration_s: 2");
  auto rows = Concat(YamlRows("s.yaml", base, "name"),
                     NumberRows("s.yaml", base, "duration_s: 2", "duration_s", "duration_s", kNotANumber));
  rows = Concat(
      rows, NumberRows("s.yaml", base, "duration_s: 2", "duration_s", "duration_s", {"0", "-0", "-1", "1e-9", "1e9"}));
  rows = Concat(rows, NumberRows("s.yaml", base, "radius_m: 1.0", "radius_m", "trajectory.radius_m",
                                 {"0", "-1", ".nan", "[1, 2]"}));
  rows.push_back(
      {"center_two_entries", {{"s.yaml", Replace(base, "[0, 0, 1]", "[0, 1]")}}, "s.yaml", "trajectory.center_m"});
  rows.push_back({"center_a_map", {{"s.yaml", Replace(base, "[0, 0, 1]", "{x: 1}")}}, "s.yaml", "trajectory.center_m"});
  rows.push_back(
      {"no_trajectory", {{"s.yaml", Replace(base, "trajectory:", "# trajectory:")}}, "s.yaml", "trajectory"});
  rows.push_back(
      {"unknown_vehicle", {{"s.yaml", Replace(base, "vehicle: paper_table1", "vehicle: nope")}}, "s.yaml", "vehicle"});
  rows.push_back(
      {"vehicle_a_list", {{"s.yaml", Replace(base, "vehicle: paper_table1", "vehicle: [1]")}}, "s.yaml", "vehicle"});
  // Gains for the other controller: the scenario flies SMC, the file holds PD gains.
  rows.push_back({"gains_for_the_wrong_controller",
                  {{"s.yaml", Replace(base, "gains: paper_smc", "gains: pd.yaml")},
                   {"pd.yaml", Source("data/gains/paper_pd.yaml")}},
                  "s.yaml",
                  "controller"});
  ExpectBadInput("scenario", "simulate --no-plots --scenario @/s.yaml --out @/out", rows);
}

TEST(MalformedInput, VehicleFile) {
  const std::string base = Source("data/vehicles/paper_table1.yaml");
  auto rows = Concat(YamlRows("v.yaml", base, "name"),
                     NumberRows("v.yaml", base, "mass_kg: 2.0", "mass_kg", "mass_kg", kNotANumber));
  rows = Concat(rows, NumberRows("v.yaml", base, "mass_kg: 2.0", "mass_kg", "mass_kg", {"0", "-0", "-2"}));
  rows = Concat(rows, NumberRows("v.yaml", base, "arm_length_m: 0.20", "arm_length_m", "arm_length_m", {"0", "-0.2"}));
  rows = Concat(rows, NumberRows("v.yaml", base, "gravity_mps2: 9.81", "gravity_mps2", "gravity_mps2", {"0", "-9.81"}));
  const std::string inertia = "inertia_kgm2: [1.25, 1.25, 2.5]";
  for (const auto& [name, value] :
       std::vector<std::pair<std::string, std::string>>{{"inertia_zero", "[0, 1.25, 2.5]"},
                                                        {"inertia_negative", "[-1.25, 1.25, 2.5]"},
                                                        {"inertia_two_entries", "[1.25, 1.25]"},
                                                        {"inertia_a_map", "{xx: 1}"},
                                                        {"inertia_impossible", "[1, 1, 100]"},
                                                        {"inertia_nan", "[1.25, .nan, 2.5]"}}) {
    rows.push_back({name, {{"v.yaml", Replace(base, inertia, "inertia_kgm2: " + value)}}, "v.yaml", ""});
  }
  rows.push_back({"no_mass", {{"v.yaml", Replace(base, "mass_kg: 2.0", "")}}, "v.yaml", "mass_kg"});
  ExpectBadInput("vehicle", "simulate --no-plots --scenario circle --vehicle @/v.yaml --out @/out", rows);
}

TEST(MalformedInput, GainsFile) {
  const std::string base = Source("data/gains/paper_smc.yaml");
  auto rows = YamlRows("g.yaml", base, "controller");
  rows.push_back({"unknown_controller",
                  {{"g.yaml", Replace(base, "controller: smc", "controller: lqr")}},
                  "g.yaml",
                  "controller"});
  ExpectBadInput("gains_simulate", "simulate --no-plots --scenario circle --gains @/g.yaml --out @/out", rows);
  ExpectBadInput("gains_export", "export --gains @/g.yaml --out @/out",
                 {{"empty", {{"g.yaml", ""}}, "g.yaml", ""},
                  {"duplicate_key", {{"g.yaml", base + "\ncontroller: smc\n"}}, "g.yaml", "controller"},
                  {"a_folder", {{"g.yaml", kFolder}}, "g.yaml", ""}});
}

TEST(MalformedInput, TuningConfig) {
  const std::string base = Source("data/tuning/default.yaml");
  auto rows = YamlRows("t.yaml", base, "schema");
  ExpectBadInput("tuning", "tune --no-progress --config @/t.yaml --out @/out", rows);
}

TEST(MalformedInput, SweepConfig) {
  const std::string base = Source("data/sweeps/default.yaml");
  std::string key;
  for (const auto& l : Lines(base)) {
    if (key.empty() && !l.empty() && l[0] != '#' && l[0] != ' ') key = l.substr(0, l.find(':'));
  }
  ExpectBadInput("sweep", "sweep --no-progress --no-plots --samples 2 --config @/w.yaml --out @/out",
                 YamlRows("w.yaml", base, key));
}

TEST(MalformedInput, CalibrationFileForExportAndTune) {
  const std::string base = Source("fuzz/corpus/calibration/calibrated_survey.yaml");
  auto rows = YamlRows("c.yaml", base, "method");
  rows.push_back({"anchor_position_nan",
                  {{"c.yaml", Replace(base, "position_m: [-2.96", "position_m: [.nan, -2.96")}},
                  "c.yaml",
                  ""});
  rows.push_back({"negative_sigma",
                  {{"c.yaml", Replace(base, "range_bias_sigma_m: 0.03796807016120281", "range_bias_sigma_m: -0.03")}},
                  "c.yaml",
                  ""});
  ExpectBadInput("calibration_export", "export --gains paper_smc --calibration @/c.yaml --out @/out", rows);
  // Three anchors where the estimated-state scenarios need at least four.
  std::string three = base;
  three = three.substr(0, three.find("  - id: 3")) + three.substr(three.find("range_model:"));
  ExpectBadInput("calibration_tune", "tune --no-progress --config estimated_state --calibration @/c.yaml --out @/out",
                 {{"three_anchors", {{"c.yaml", three}}, "c.yaml", ""},
                  {"duplicate_key", {{"c.yaml", base + "\nmethod: survey\n"}}, "c.yaml", "method"}});
}

// A valid flight-log folder, made once by the program itself (2 s of the helix
// with its IMU, UWB and motion-capture truth).
const std::map<std::string, std::string>& BaseLog() {
  static const std::map<std::string, std::string> log = [] {
    const fs::path dir = TempRoot() / "base_log";
    fs::remove_all(dir);
    const std::string cmd =
        std::string(QUADSMC_BIN) +
        " simulate --scenario experiment_helix_smc --flight-log --no-plots --log-rate-hz 10 --out " + dir.string() +
        " >/dev/null 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
    std::map<std::string, std::string> files;
    for (const auto& e : fs::directory_iterator(dir / "flight_log")) {
      files["log/" + e.path().filename().string()] = quadsmc::test::FileBytes(e.path());
    }
    files["log/imu.csv"] = Head(files["log/imu.csv"], 2001);
    files["log/uwb.csv"] = Head(files["log/uwb.csv"], 801);
    files["log/truth.csv"] = Head(files["log/truth.csv"], 201);
    return files;
  }();
  return log;
}

Row LogRow(const std::string& name, const std::string& file, const std::string& field,
           const std::function<void(std::map<std::string, std::string>&)>& edit) {
  auto files = BaseLog();
  edit(files);
  return {name, files, file, field};
}

// The mistakes of a CSV file of the log: `csv` is its name in log/, `col` a numeric
// column other than t and `col_name` its header name.
std::vector<Row> CsvRows(const std::string& csv, std::size_t col, const std::string& col_name) {
  const std::string f = "log/" + csv;
  const std::string k = csv.substr(0, csv.find('.'));
  const auto edit = [&](std::function<std::string(const std::string&)> fn) {
    return [f, fn](std::map<std::string, std::string>& m) { m[f] = fn(m[f]); };
  };
  std::vector<Row> rows = {
      LogRow(k + "_empty", f, "", edit([](const std::string&) { return std::string(); })),
      LogRow(k + "_header_only", f, "", edit([](const std::string& t) { return Head(t, 1); })),
      LogRow(k + "_no_header", f, "t", edit([](const std::string& t) {
               auto l = Lines(t);
               l.erase(l.begin());
               return Join(l);
             })),
      LogRow(k + "_tab_separated", f, "t", edit([](const std::string& t) {
               std::string s = t;
               std::replace(s.begin(), s.end(), ',', '\t');
               return s;
             })),
      LogRow(k + "_time_backwards", f, "t", edit([](const std::string& t) { return SwapLines(t, 5, 21); })),
      LogRow(k + "_time_nan", f, "t", edit([](const std::string& t) { return SetCell(t, 5, 0, "nan"); })),
      LogRow(k + "_column_missing", f, "", edit([](const std::string& t) { return DropLastColumn(t); })),
      // The last column renamed as the first.
      LogRow(k + "_column_twice", f, "t", edit([](const std::string& t) {
               const std::string header = Lines(t).front();
               return SetCell(t, 0, static_cast<std::size_t>(std::count(header.begin(), header.end(), ',')), "t");
             })),
      LogRow(k + "_row_too_long", f, "", edit([col](const std::string& t) { return SetCell(t, 5, col, "1,2"); })),
      LogRow(k + "_row_too_short", f, "", edit([](const std::string& t) { return DropLastCell(t, 5); })),
      LogRow(k + "_long_line", f, col_name,
             edit([col](const std::string& t) { return SetCell(t, 5, col, std::string(3'000'000, '1') + "x"); })),
      LogRow(k + "_binary", f, "t", edit([](const std::string&) { return std::string("\x00\xff\xfe\x01", 4) + "\n"; })),
      LogRow(k + "_a_folder", f, "", [f](std::map<std::string, std::string>& m) { m[f] = kFolder; }),
  };
  for (const std::string v : {"nan", "inf", "-inf", "1e400", "0x1p3", "", "abc", "1.2.3"}) {
    rows.push_back(LogRow(k + "_cell_" + (v.empty() ? std::string("empty") : v), f, col_name,
                          edit([col, v](const std::string& t) { return SetCell(t, 5, col, v); })));
  }
  return rows;
}

TEST(MalformedInput, FlightLogFolder) {
  auto rows = Concat(CsvRows("imu.csv", 1, "gx"), CsvRows("uwb.csv", 2, "range"));
  rows = Concat(rows, CsvRows("truth.csv", 1, "x"));
  const auto set = [](const std::string& f, const std::string& text) {
    return [f, text](std::map<std::string, std::string>& m) { m["log/" + f] = text; };
  };
  const auto edit = [](const std::string& f, std::function<std::string(const std::string&)> fn) {
    return [f, fn](std::map<std::string, std::string>& m) { m["log/" + f] = fn(m["log/" + f]); };
  };
  // One sample per time stamp for the IMU and the motion capture; a range may share its
  // time with other anchors' ranges, but not with its own.
  rows.push_back(LogRow("imu_time_repeated", "log/imu.csv", "t",
                        edit("imu.csv", [](const std::string& t) { return DuplicateLine(t, 5); })));
  rows.push_back(LogRow("truth_time_repeated", "log/truth.csv", "t",
                        edit("truth.csv", [](const std::string& t) { return DuplicateLine(t, 5); })));
  rows.push_back(LogRow("uwb_row_repeated", "log/uwb.csv", "anchor",
                        edit("uwb.csv", [](const std::string& t) { return DuplicateLine(t, 5); })));
  rows.push_back(LogRow("uwb_negative_range", "log/uwb.csv", "range",
                        edit("uwb.csv", [](const std::string& t) { return SetCell(t, 5, 2, "-1"); })));
  rows.push_back(LogRow("uwb_unknown_anchor", "log/uwb.csv", "anchor",
                        edit("uwb.csv", [](const std::string& t) { return SetCell(t, 5, 1, "77"); })));
  rows.push_back(LogRow("uwb_fractional_anchor", "log/uwb.csv", "anchor",
                        edit("uwb.csv", [](const std::string& t) { return SetCell(t, 5, 1, "1.5"); })));
  rows.push_back(LogRow("truth_zero_quaternion", "log/truth.csv", "qw", edit("truth.csv", [](const std::string& t) {
                          std::string s = t;
                          for (std::size_t c = 4; c < 8; ++c) s = SetCell(s, 5, c, "0");
                          return s;
                        })));
  rows.push_back(LogRow("anchors_empty", "log/anchors.yaml", "", set("anchors.yaml", "")));
  rows.push_back(LogRow("anchors_none", "log/anchors.yaml", "anchors", set("anchors.yaml", "anchors: []\n")));
  rows.push_back(LogRow("anchors_missing", "log/anchors.yaml", "",
                        [](std::map<std::string, std::string>& m) { m.erase("log/anchors.yaml"); }));
  rows.push_back(LogRow("anchors_a_folder", "log/anchors.yaml", "", set("anchors.yaml", kFolder)));
  rows.push_back(LogRow("anchors_key_twice", "log/anchors.yaml", "anchors",
                        edit("anchors.yaml", [](const std::string& t) { return t + "anchors: []\n"; })));
  rows.push_back(LogRow("anchors_id_twice", "log/anchors.yaml", "anchors[1].id",
                        edit("anchors.yaml", [](const std::string& t) { return Replace(t, "id: 1,", "id: 0,"); })));
  rows.push_back(
      LogRow("anchors_negative_sigma", "log/anchors.yaml", "anchors[0].sigma",
             edit("anchors.yaml", [](const std::string& t) { return Replace(t, "sigma: 0.1}", "sigma: -0.1}"); })));
  rows.push_back(
      LogRow("anchors_hex_position", "log/anchors.yaml", "anchors[0].position[0]",
             edit("anchors.yaml", [](const std::string& t) { return Replace(t, "position: [-", "position: [0x1"); })));
  rows.push_back(LogRow("log_yaml_gravity_zero", "log/log.yaml", "gravity", edit("log.yaml", [](const std::string& t) {
                          return Replace(t, "gravity: 9.81", "gravity: 0");
                        })));
  rows.push_back(LogRow("log_yaml_key_twice", "log/log.yaml", "gravity",
                        edit("log.yaml", [](const std::string& t) { return t + "gravity: 9.8\n"; })));
  rows.push_back(LogRow("log_yaml_map_as_key", "log/log.yaml", "",
                        edit("log.yaml", [](const std::string& t) { return t + "? [a]\n: 1\n"; })));
  rows.push_back(LogRow("log_yaml_a_list", "log/log.yaml", "<root>", set("log.yaml", "- 1\n")));
  rows.push_back(LogRow("log_yaml_a_folder", "log/log.yaml", "", set("log.yaml", kFolder)));
  rows.push_back(LogRow("no_sensor_files", "log", "", [](std::map<std::string, std::string>& m) {
    m = {{"log/log.yaml", m["log/log.yaml"]}};
  }));
  rows.push_back(LogRow("log_is_a_file", "log", "", [](std::map<std::string, std::string>& m) { m = {{"log", "x"}}; }));
  const std::string arm = "arm_length_m: 0.2\nyaw_moment_per_thrust_m: 0.016\n";
  std::string motors = "t,T1,T2,T3,T4\n";
  for (int i = 0; i < 200; ++i) motors += std::to_string(i * 0.01) + ",5,5,5,5\n";
  rows.push_back(LogRow("motors_without_mixer", "log/log.yaml", "arm_length_m", set("motors.csv", motors)));
  rows.push_back(LogRow("motors_time_repeated", "log/motors.csv", "t", [&](std::map<std::string, std::string>& m) {
    m["log/motors.csv"] = DuplicateLine(motors, 3);
    m["log/log.yaml"] += arm;
  }));
  rows.push_back(LogRow("motors_negative_thrust", "log/motors.csv", "T2", [&](std::map<std::string, std::string>& m) {
    m["log/motors.csv"] = SetCell(motors, 3, 2, "-1");
    m["log/log.yaml"] += arm;
  }));
  const std::string ar = "t,a,b,range\n0,0,1,5.9\n0,0,2,8.4\n";
  rows.push_back(LogRow("anchor_ranges_same_anchor", "log/anchor_ranges.csv", "b",
                        set("anchor_ranges.csv", Replace(ar, "0,0,2", "0,2,2"))));
  rows.push_back(LogRow("anchor_ranges_unknown_anchor", "log/anchor_ranges.csv", "b",
                        set("anchor_ranges.csv", Replace(ar, "0,0,2", "0,0,9"))));
  ExpectBadInput("flight_log", "calibrate --log @/log --out @/out/c.yaml", rows);
}

TEST(MalformedInput, CalibrateOptionsFile) {
  auto with = [](const std::string& name, const std::string& text, const std::string& field) {
    auto files = BaseLog();
    files["o.yaml"] = text;
    return Row{name, files, "o.yaml", field};
  };
  ExpectBadInput("calibrate_options", "calibrate --options @/o.yaml --log @/log --out @/out/c.yaml",
                 {with("empty", "", ""), with("unknown_key", "survey: {frobnicate: 1}\n", "survey.frobnicate"),
                  with("section_twice", "survey: {}\nsurvey: {}\n", "survey"), with("map_as_key", "? [a]\n: 1\n", ""),
                  with("a_folder", kFolder, ""), with("section_a_list", "survey: [1]\n", "survey"),
                  with("unknown_method", "method: magic\n", "method")});
}

TEST(MalformedInput, TrajectoryCsv) {
  const std::string scenario =
      "vehicle: paper_table1\ncontroller: smc\ngains: paper_smc\nduration_s: 2\ntrajectory: {type: csv, file: t.csv}\n";
  const std::string base = "t,x,y,z,yaw\n0,0,0,0,0\n1,1,0,1,0\n2,1,1,1,0\n3,0,1,1,0\n";
  const auto row = [&](const std::string& name, const std::string& csv, const std::string& field) {
    return Row{name, {{"s.yaml", scenario}, {"t.csv", csv}}, "t.csv", field};
  };
  std::vector<Row> rows = {
      row("empty", "", ""),
      row("header_only", "t,x,y,z,yaw\n", ""),
      row("one_row", "t,x,y,z,yaw\n0,0,0,0,0\n", ""),
      row("no_header", "0,0,0,0,0\n1,1,0,1,0\n", "t"),
      row("tab_separated", "t\tx\ty\tz\tyaw\n0\t0\t0\t0\t0\n1\t1\t0\t1\t0\n", "t"),
      row("time_backwards", Replace(base, "2,1,1,1,0", "0.5,1,1,1,0"), "t"),
      row("time_repeated", Replace(base, "2,1,1,1,0", "1,1,1,1,0"), "t"),
      row("column_missing", "t,x,y,z\n0,0,0,0\n1,1,0,1\n", "yaw"),
      row("column_twice", "t,x,y,z,yaw,yaw\n0,0,0,0,0,0\n1,1,0,1,0,0\n", "yaw"),
      row("row_too_long", Replace(base, "1,1,0,1,0", "1,1,0,1,0,7"), ""),
      row("row_too_short", Replace(base, "1,1,0,1,0", "1,1,0,1"), ""),
      row("trailing_comma", Replace(base, "1,1,0,1,0", "1,1,0,1,0,"), ""),
      row("truncated_last_line", base.substr(0, base.size() - 3), ""),
      row("long_line", Replace(base, "1,1,0,1,0", "1," + std::string(3'000'000, '1') + "x,0,1,0"), "x"),
      row("a_folder", kFolder, ""),
  };
  for (const std::string v : {"nan", "inf", "1e400", "0x1p0", "", "abc"}) {
    rows.push_back(
        row("cell_" + (v.empty() ? std::string("empty") : v), Replace(base, "1,1,0,1,0", "1," + v + ",0,1,0"), "x"));
  }
  rows.push_back({"missing", {{"s.yaml", scenario}}, "t.csv", ""});
  ExpectBadInput("trajectory_csv", "simulate --no-plots --scenario @/s.yaml --out @/out", rows);
}

}  // namespace
