// The pieces quadsmc_config.h is assembled from, each alone: float32 literals,
// the writer's lines and recorded values, the declaration fix-up, the CRC, the
// non-finite check and the calibration section's present/absent macros.
#include "quadsmc/firmware/config_writer.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/core/estimation/random.h"
#include "quadsmc/firmware/checksums.h"
#include "quadsmc/firmware/config_sections.h"

namespace quadsmc::firmware {
namespace {

TEST(FloatLiteral, ParsesBackToTheSameFloat) {
  // GIVEN seeded floats over 40 decades and the special forms (integers, tiny, negative)
  estimation::Rng rng(3);
  for (int i = 0; i < 2000; ++i) {
    const float f = static_cast<float>((rng.Uniform() - 0.5) * std::pow(10.0, 40.0 * rng.Uniform() - 20.0));
    const std::string lit = FloatLiteral(f);
    // THEN the literal is a C float literal (ends in f, has a '.' or exponent) that reads back bit for bit
    ASSERT_EQ(lit.back(), 'f');
    ASSERT_NE(lit.find_first_of(".eE"), std::string::npos) << lit;
    EXPECT_EQ(std::strtof(lit.c_str(), nullptr), f) << lit;
  }
  EXPECT_EQ(FloatLiteral(1.0f), "1.0f");
  EXPECT_EQ(FloatLiteral(-2.0f), "-2.0f");
  EXPECT_EQ(FloatLiteral(1e-5f), "9.99999975e-06f");
}

TEST(ConfigWriter, RecordsEachValueInOrderWithItsLine) {
  ConfigWriter w;
  w.Line("struct {");
  w.Source("test.yaml:3 a");
  w.Float(2, ".a = ", "x.a", 0.5, "m");
  w.Floats(2, ".b = ", "x.b", {1.0f, 2.0f, 3.0f}, "1/s");
  w.Int(2, ".c = ", "x.c", 7, "-");
  w.Floats(2, ".M = ", "x.M", Float33(Mat3d::Identity()), "-", 3);
  EXPECT_EQ(w.text(),
            "struct {\n"
            "  .a = 0.5f,  /* x.a [m]; from test.yaml:3 a */\n"
            "  .b = {1.0f, 2.0f, 3.0f},  /* x.b [1/s] */\n"
            "  .c = 7,  /* x.c [-] */\n"
            "  .M = {{1.0f, 0.0f, 0.0f}, {0.0f, 1.0f, 0.0f}, {0.0f, 0.0f, 1.0f}},  /* x.M [-] */\n");
  ASSERT_EQ(w.entries().size(), 4u);
  // The source applies to the next value only.
  EXPECT_EQ(w.entries()[0].source, "test.yaml:3 a");
  EXPECT_EQ(w.entries()[1].source, "");
  EXPECT_EQ(w.entries()[2].i, std::vector<int>{7});
  EXPECT_EQ(w.entries()[3].f.size(), 9u);
}

TEST(CloseArrayDeclarations, TurnsOnlyTheValueAfterADeclarationIntoAStatement) {
  const std::string in =
      "static const float a[3] =\n"
      "  {1.0f, 2.0f, 3.0f},  /* a [m] */\n"
      "static const s b = {\n"
      "  .x = {1.0f, 2.0f, 3.0f},  /* b.x [m] */\n"
      "};\n";
  EXPECT_EQ(CloseArrayDeclarations(in),
            "static const float a[3] =\n"
            "  {1.0f, 2.0f, 3.0f};  /* a [m] */\n"
            "static const s b = {\n"
            "  .x = {1.0f, 2.0f, 3.0f},  /* b.x [m] */\n"
            "};\n");
}

TEST(ValuesCrc, IsTheCrcOfTheLittleEndianBinary32BytesInOrder) {
  ConfigWriter w;
  w.Float(0, "", "a", 1.0, "-");  // 0x3F800000
  w.Int(0, "", "b", -1, "-");     // 0xFFFFFFFF
  const std::string bytes("\x00\x00\x80\x3F\xFF\xFF\xFF\xFF", 8);
  EXPECT_EQ(ValuesCrc(w.entries()), Crc32(bytes));
  // Order matters: the same values the other way round give another CRC.
  ConfigWriter swapped;
  swapped.Int(0, "", "b", -1, "-");
  swapped.Float(0, "", "a", 1.0, "-");
  EXPECT_NE(ValuesCrc(swapped.entries()), ValuesCrc(w.entries()));
  EXPECT_EQ(Hex32(0xCBF43926u), "0xCBF43926U");
}

TEST(FirstNonFiniteEntry, FindsAValueThatOverflowsFloat32) {
  ConfigWriter w;
  w.Float(0, "", "fine", 1e38, "-");
  w.Float(0, "", "overflows", 1e39, "-");  // finite in double, infinite in float32
  w.Float(0, "", "nan", std::numeric_limits<double>::quiet_NaN(), "-");
  const auto bad = FirstNonFiniteEntry(w.entries());
  ASSERT_TRUE(bad.has_value());
  EXPECT_EQ(bad->path, "overflows");
  ConfigWriter ok;
  ok.Floats(0, "", "v", {1.0f, -3.0f}, "-");
  EXPECT_FALSE(FirstNonFiniteEntry(ok.entries()).has_value());
}

TEST(CalibrationSection, SaysWhatIsAbsentAndWritesOnlyWhatIsPresent) {
  // GIVEN no calibration: one absent part, no values
  {
    ConfigWriter w;
    EXPECT_EQ(WriteCalibrationSection(std::nullopt, &w), std::vector<std::string>{"calibration"});
    EXPECT_NE(w.text().find("#define QUADSMC_CONFIG_HAS_CALIBRATION 0"), std::string::npos);
    EXPECT_TRUE(w.entries().empty());
  }
  // GIVEN anchors and a range model with only a scale: the rest is named absent
  io::CalibrationFile cal;
  io::CalibratedAnchor a;
  a.id = 4;
  a.p_WA_m = Vec3d(1.0, 2.0, 3.0);
  a.range_bias_m = 0.05;
  cal.anchors.push_back(a);
  cal.range_model = io::CalibratedRangeModel{};
  cal.range_model->scale = 1e-3;
  ConfigWriter w;
  const std::vector<std::string> absent = WriteCalibrationSection(cal, &w);
  EXPECT_EQ(absent, (std::vector<std::string>{"range_model.scale_sigma", "range_model.tag_offset_B_m",
                                              "range_model.tag_offset_sigma_m", "range_model.tag_anisotropy_B_m",
                                              "range_model.tag_anisotropy_sigma_m", "imu"}));
  const std::string h = w.text();
  EXPECT_NE(h.find("#define QUADSMC_CONFIG_HAS_ANCHORS 1"), std::string::npos);
  EXPECT_NE(h.find("#define QUADSMC_CONFIG_ANCHOR_COUNT 1"), std::string::npos);
  EXPECT_NE(h.find("#define QUADSMC_CONFIG_HAS_RANGE_MODEL_SCALE 1"), std::string::npos);
  EXPECT_NE(h.find("#define QUADSMC_CONFIG_HAS_RANGE_MODEL_TAG_OFFSET_B_M 0"), std::string::npos);
  EXPECT_NE(h.find("#define QUADSMC_CONFIG_HAS_IMU 0"), std::string::npos);
  // THEN the values are the anchor's (id, position, bias flag and bias, the two absent-sigma flags) and the scale
  std::vector<std::string> paths;
  for (const ConfigEntry& e : w.entries()) paths.push_back(e.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"anchors[0].id", "anchors[0].position_W_m", "anchors[0].has_range_bias",
                                             "anchors[0].range_bias_m", "anchors[0].has_position_sigma",
                                             "anchors[0].has_range_bias_sigma", "range_model.scale"}));
}

}  // namespace
}  // namespace quadsmc::firmware
