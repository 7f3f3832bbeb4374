// What every reader accepts and refuses in the text itself: CRLF line ends and a
// UTF-8 byte-order mark are accepted (Windows editors and loggers write them) and
// give exactly the values of the plain file; UTF-16, folders, hexadecimal numbers
// and keys given twice are refused with one line naming the file.
#include "quadsmc/io/text_file.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/io/csv_table.h"
#include "quadsmc/io/flight_log.h"
#include "quadsmc/io/scenario_io.h"
#include "quadsmc/io/yaml_reader.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

class TextFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("quadsmc_text_file_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& bytes) {
    fs::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return (dir_ / name).string();
  }
  fs::path dir_;
};

std::string Crlf(const std::string& text) {
  std::string out;
  for (const char c : text) out += c == '\n' ? std::string("\r\n") : std::string(1, c);
  return out;
}

const std::string kBom = "\xEF\xBB\xBF";

TEST_F(TextFileTest, ByteOrderMarkIsDroppedAndUtf16Refused) {
  EXPECT_EQ(ReadTextFile(Write("a.txt", kBom + "t,x\n")), "t,x\n");
  EXPECT_EQ(ReadTextFile(Write("b.txt", "t,x\n")), "t,x\n");
  try {
    ReadTextFile(Write("c.txt", std::string("\xFF\xFEt\0,\0", 6)));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("save it as UTF-8"), std::string::npos) << e.what();
  }
}

TEST_F(TextFileTest, AFolderOrAMissingFileIsNamed) {
  fs::create_directories(dir_ / "folder.yaml");
  try {
    ReadTextFile((dir_ / "folder.yaml").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir_ / "folder.yaml").string() + ": is a folder, not a file");
  }
  EXPECT_THROW(ReadTextFile((dir_ / "nope.yaml").string()), InputError);
  EXPECT_EQ(NotAFileReason((dir_ / "folder.yaml").string()), "is a folder, not a file");
  EXPECT_EQ(NotAFileReason((dir_ / "nope.yaml").string()), "no such file");
}

TEST_F(TextFileTest, ExcerptKeepsMessagesShort) {
  const std::string line(2'000'000, '1');
  EXPECT_LT(Excerpt(line).size(), 120u);
  EXPECT_EQ(Excerpt("short"), "short");
}

TEST_F(TextFileTest, CsvWithCrlfAndByteOrderMarkReadsTheSameValues) {
  const std::string csv = "t,x,y,z,yaw\n0,0,0,1,0\n1,1,0.5,1,0.25\n2,1,1,1,0.5\n";
  const CsvTable plain = ReadCsv(Write("p.csv", csv), {"t", "x", "y", "z", "yaw"});
  for (const std::string& variant : {kBom + csv, Crlf(csv), kBom + Crlf(csv)}) {
    const CsvTable t = ReadCsv(Write("v.csv", variant), {"t", "x", "y", "z", "yaw"});
    EXPECT_EQ(t.rows, plain.rows);
    EXPECT_EQ(t.lines, plain.lines);
  }
  // The trajectory reader is the same reader.
  const Trajectory a = ReadTrajectoryCsv(Write("a.csv", csv));
  const Trajectory b = ReadTrajectoryCsv(Write("b.csv", kBom + Crlf(csv)));
  for (const double t : {0.0, 0.7, 1.5, 2.0}) EXPECT_EQ(a.Evaluate(t).p_WD, b.Evaluate(t).p_WD) << t;
}

TEST_F(TextFileTest, FlightLogWithCrlfAndByteOrderMarkReadsTheSameLog) {
  const std::string anchors =
      "anchors:\n  - {id: 0, position: [0, 0, 2], sigma: 0.3}\n  - {id: 1, position: [0, 4, 2]}\n";
  const std::string uwb = "t,anchor,range\n0.0,0,2.5\n0.0,1,3.1\n0.1,0,2.6\n";
  const std::string imu = "t,gx,gy,gz,ax,ay,az\n0.0,0,0,0,0,0,9.81\n0.01,0.1,0,0,0,0,9.8\n";
  for (const bool odd : {false, true}) {
    const std::string name = odd ? "crlf_bom" : "plain";
    const auto v = [&](const std::string& text) { return odd ? kBom + Crlf(text) : text; };
    Write(name + "/anchors.yaml", v(anchors));
    Write(name + "/uwb.csv", v(uwb));
    Write(name + "/imu.csv", v(imu));
  }
  const FlightLog a = ReadFlightLog((dir_ / "plain").string());
  const FlightLog b = ReadFlightLog((dir_ / "crlf_bom").string());
  ASSERT_EQ(a.uwb.size(), b.uwb.size());
  for (std::size_t i = 0; i < a.uwb.size(); ++i) {
    EXPECT_EQ(a.uwb[i].t_s, b.uwb[i].t_s);
    EXPECT_EQ(a.uwb[i].range_m, b.uwb[i].range_m);
    EXPECT_EQ(a.uwb[i].line, b.uwb[i].line);
  }
  ASSERT_EQ(a.imu.size(), b.imu.size());
  EXPECT_EQ(a.imu[1].w_m_B, b.imu[1].w_m_B);
  ASSERT_EQ(a.anchors.size(), b.anchors.size());
  EXPECT_EQ(a.anchors[1].p_WA, b.anchors[1].p_WA);
}

TEST_F(TextFileTest, ScenarioWithCrlfAndByteOrderMarkReadsTheSameScenario) {
  const std::string yaml =
      "name: s\nvehicle: paper_table1\ncontroller: smc\ngains: paper_smc\nduration_s: 3\n"
      "trajectory: {type: circle, center_m: [0, 0, 1], radius_m: 0.5}\n";
  const Scenario a = ReadScenario(Write("a.yaml", yaml));
  const Scenario b = ReadScenario(Write("b.yaml", kBom + Crlf(yaml)));
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.vehicle.mass_kg, b.vehicle.mass_kg);
  EXPECT_EQ(a.trajectory.Evaluate(1.0).p_WD, b.trajectory.Evaluate(1.0).p_WD);
}

TEST_F(TextFileTest, YamlKeysTwiceNonScalarKeysAndHexNumbersAreRefused) {
  const auto error_of = [&](const std::string& text) -> std::string {
    try {
      YamlMap m(LoadYamlFile(Write("k.yaml", text)), (dir_ / "k.yaml").string(), "");
      (void)m.GetDouble("a", 0.0);
      m.Ignore("b");
      m.Finish();
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("a: 1\nb: 2\na: 3\n").find(":3: field 'a': given twice (first on line 1)"), std::string::npos);
  EXPECT_NE(error_of("a: 1\n? [x, y]\n: 2\n").find("a key must be a plain name"), std::string::npos);
  EXPECT_NE(error_of("a: 0x10\n").find("field 'a': expected a decimal number, got '0x10'"), std::string::npos);
  EXPECT_NE(error_of("a: -0x1p3\n").find("expected a decimal number"), std::string::npos);
  EXPECT_NE(error_of("a: 1e400\n").find("out of the range of a double"), std::string::npos);
  EXPECT_EQ(error_of("a: 1e3\nb: 2\n"), "");
  EXPECT_EQ(error_of("a: -0.5e-3\n"), "");
}

TEST_F(TextFileTest, RepeatedTimeStampsAreRefusedWhereEachSampleHasItsOwn) {
  const std::string csv = "t,x\n0,1\n0.1,2\n0.1,3\n";
  const CsvTable t = ReadCsv(Write("r.csv", csv), {"t", "x"});
  EXPECT_NO_THROW(CheckTimeOrder(t, TimeOrder::kNonDecreasing));
  try {
    CheckTimeOrder(t, TimeOrder::kStrictlyIncreasing);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "t");
  }
}

}  // namespace
}  // namespace quadsmc::io
