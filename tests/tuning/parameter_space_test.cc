#include "quadsmc/tuning/parameter_space.h"

#include <cmath>
#include <iterator>

#include <gtest/gtest.h>

#include "tests/common/random_states.h"

namespace quadsmc::tuning {
namespace {

// Round trips pass through exp(log(x)): a few ulps.
constexpr double kRoundTripTol = 1e-12;

TEST(ParameterSpace, TiedAxesMoveTogetherAndFrozenGainsStay) {
  // GIVEN x = y tied for c, z alone for c, and all three axes of inner.beta tied
  const SmcGains start;
  ParameterSpace space(start, {{"outer.c", AxisSet::kXY, 0.1, 10.0, true},
                               {"outer.c", AxisSet::kZ, 0.1, 10.0, true},
                               {"inner.beta", AxisSet::kAll, 1.0, 100.0, true},
                               {"inner.epsilon", AxisSet::kAll, 0.1, 2.0, false}});
  estimation::Rng rng(42);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<double> u(4);
    const auto lo = space.lower(), hi = space.upper();
    for (int i = 0; i < 4; ++i) u[i] = test::UniformIn(rng, lo[i], hi[i]);
    // WHEN mapped to gains
    const auto g = std::get<SmcGains>(space.ToGains(u));
    // THEN tied components are equal, each equals its parameter's value, and others are untouched
    EXPECT_EQ(g.outer.c.x(), g.outer.c.y());
    EXPECT_NEAR(g.outer.c.x(), std::exp(u[0]), kRoundTripTol * std::exp(u[0]));
    EXPECT_NEAR(g.outer.c.z(), std::exp(u[1]), kRoundTripTol * std::exp(u[1]));
    EXPECT_EQ(g.inner.beta.x(), g.inner.beta.z());
    EXPECT_EQ(g.inner.epsilon, u[3]);  // linear scale: the coordinate is the value
    EXPECT_EQ(g.outer.k, start.outer.k);
    EXPECT_EQ(g.inner.lambda, start.inner.lambda);
    // and the values read back from the gains are the coordinates' values
    const auto v = space.ValuesOf(space.ToGains(u));
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(space.ToCoordinate(i, v[i]), u[i], 1e-10);
  }
}

TEST(ParameterSpace, StartIsClampedIntoBoundsAndFlagged) {
  const SmcGains start;  // c = 1.35
  ParameterSpace inside(start, {{"outer.c", AxisSet::kAll, 0.1, 10.0, true}});
  EXPECT_FALSE(inside.start_was_clamped());
  EXPECT_NEAR(std::exp(inside.start()[0]), 1.35, 1e-12);
  ParameterSpace outside(start, {{"outer.c", AxisSet::kAll, 2.0, 10.0, true}});
  EXPECT_TRUE(outside.start_was_clamped());
  EXPECT_NEAR(std::exp(outside.start()[0]), 2.0, 1e-12);
}

TEST(ParameterSpace, RejectsUnknownGainsOverlapsAndBadBounds) {
  EXPECT_THROW(ParameterSpace(SmcGains{}, {{"outer.kp", AxisSet::kAll, 1, 2, true}}), std::invalid_argument);
  EXPECT_THROW(ParameterSpace(PdGains{}, {{"outer.c", AxisSet::kAll, 1, 2, true}}), std::invalid_argument);
  EXPECT_THROW(ParameterSpace(SmcGains{}, {{"outer.c", AxisSet::kAll, 1, 2, true}, {"outer.c", AxisSet::kZ, 1, 2, true}}),
               std::invalid_argument);
  EXPECT_THROW(ParameterSpace(SmcGains{}, {{"outer.c", AxisSet::kAll, 3, 2, true}}), std::invalid_argument);
  EXPECT_THROW(ParameterSpace(SmcGains{}, {{"outer.c", AxisSet::kAll, 0, 2, true}}), std::invalid_argument);
  EXPECT_THROW(ParameterSpace(SmcGains{}, {{"inner.epsilon", AxisSet::kZ, 0.1, 2, true}}), std::invalid_argument);
  EXPECT_NO_THROW(ParameterSpace(PdGains{}, {{"outer.kp", AxisSet::kXY, 1, 40, true}, {"outer.kp", AxisSet::kZ, 1, 40, true}}));
}

TEST(ParameterSpace, PidGainsMapOntoTheirOwnFieldsOnly) {
  // GIVEN the PID defaults and one parameter per PID gain the tuner may move
  const PidGains start;
  const std::vector<std::string> names = GainNames("pid");
  std::vector<GainParameter> params;
  for (const std::string& n : names) params.push_back({n, AxisSet::kAll, 0.01, 1000.0, false});
  // inner.kI starts at 0: on a log scale that would be -inf, so it is linear here
  const ParameterSpace space(start, params);
  // WHEN coordinate i is set to 100 + i
  std::vector<double> u(names.size());
  for (std::size_t i = 0; i < u.size(); ++i) u[i] = 100.0 + static_cast<double>(i);
  const PidGains g = std::get<PidGains>(space.ToGains(u));
  // THEN each lands in its own field, on all three axes
  const Vec3d* fields[] = {&g.kp, &g.kd, &g.ki,   &g.integral_limit_mps2,
                           &g.kR, &g.kw, &g.kI_R, &g.integral_limit_R_radps2};
  ASSERT_EQ(names.size(), std::size(fields));
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(*fields[i], Vec3d::Constant(100.0 + static_cast<double>(i))) << names[i];
  }
  // AND a PD gain name that PID lacks is refused, as is an SMC one
  EXPECT_THROW(ParameterSpace(PidGains{}, {{"outer.c", AxisSet::kAll, 1, 2, true}}), std::invalid_argument);
  EXPECT_TRUE(GainNames("nope").empty());
}

}  // namespace
}  // namespace quadsmc::tuning
