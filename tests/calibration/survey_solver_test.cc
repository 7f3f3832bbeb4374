#include "quadsmc/calibration/survey_solver.h"

#include <cmath>
#include <map>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "quadsmc/calibration/range_residuals.h"
#include "quadsmc/core/estimation/random.h"
#include "tests/common/random_states.h"

namespace quadsmc::calibration {
namespace {

// GIVEN random poses, anchors, biases, scale, tag offset, anisotropy fields
// and projections, with every block free (per-anchor bias, scale, tag
// offset, tag and anchor fields)
// WHEN the analytic row of SurveyProblem is evaluated
// THEN residual and Jacobian equal Ceres' automatic derivatives of the
// templated AnisotropicRangeResidual (the model of range_residuals.h). Both
// are exact derivatives of one function in double precision, so they agree
// to rounding: 1e-10 on values of order 1 to 100 (whitened, sigma 0.05 m).
TEST(SurveyProblem, AnalyticRowMatchesAutomaticDifferentiation) {
  estimation::Rng rng(20261216);
  const auto uniform = [&](double lo, double hi) { return test::UniformIn(rng, lo, hi); };
  const auto vec3 = [&](double lo, double hi) { return test::UniformVec3(rng, lo, hi); };
  io::FlightLog log;
  log.meta.tag_offset_B_m = {0.02, -0.01, 0.1};
  for (int a = 0; a < 3; ++a) log.anchors.push_back({a + 1, vec3(-3.0, 3.0), 0.3});
  SurveyOptions opt;
  opt.bias = BiasModel::kPerAnchor;
  opt.estimate_scale = true;
  opt.estimate_tag_offset = true;
  opt.estimate_anisotropy = true;
  opt.anisotropy_anchor_field = true;
  constexpr double kSigma = 0.05;  // [m]
  std::vector<RangeObservation> obs;
  for (int i = 0; i < 60; ++i) {
    RangeObservation o;
    o.anchor = i % 3;
    o.p_WB = vec3(-1.5, 1.5);
    o.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(uniform(0.0, 3.1), vec3(-1.0, 1.0).normalized()));
    o.range_m = uniform(1.0, 5.0);
    obs.push_back(o);
  }
  SurveyParameters x;
  for (const auto& a : log.anchors) x.p_WA.push_back(a.p_WA + vec3(-0.2, 0.2));
  // The fields in [-1, 1) as Eigen's Random() would give, but from the seeded stream (Random() uses std::rand).
  for (int a = 0; a < 3; ++a) {
    x.bias.push_back(uniform(-0.2, 0.2));
    x.c_A.push_back(test::UniformMatrix<AnisotropyCoefficients>(rng, -1.0, 1.0) * 0.05);
    x.P_A.push_back(test::UniformMatrix<AnisotropyProjection>(rng, -1.0, 1.0));
    x.m_T.push_back(test::UniformMatrix<TagHarmonicMean>(rng, -1.0, 1.0));
  }
  x.scale = 0.03;
  x.dtag_B = vec3(-0.05, 0.05);
  x.c_T = test::UniformMatrix<TagAnisotropyCoefficients>(rng, -1.0, 1.0) * 0.05;
  const SurveyProblem problem(log, opt, obs, kSigma);
  std::map<const double*, int> col;
  for (const auto& [b, c] : problem.FreeBlocks(x)) col[b] = c;
  constexpr double kTol = 1e-10;
  for (const auto& o : obs) {
    const int a = o.anchor;
    const RangeRow row = problem.Row(x, o);
    std::map<int, double> analytic;
    for (int p = 0; p < row.n; ++p) analytic[row.col[p]] = row.J[p];
    std::unique_ptr<ceres::CostFunction> cf(AnisotropicRangeResidual::Create(o.p_WB, o.R_WB(), log.meta.tag_offset_B_m,
                                                                             x.P_A[a], x.m_T[a], o.range_m, kSigma));
    const double* blocks[] = {x.p_WA[a].data(), &x.bias[a], &x.scale, x.dtag_B.data(), x.c_A[a].data(), x.c_T.data()};
    const int sizes[] = {3, 1, 1, 3, kAnisotropyTerms, kTagAnisotropyTerms};
    std::vector<std::vector<double>> J(6);
    std::vector<double*> J_ptr;
    for (int b = 0; b < 6; ++b) {
      J[b].resize(sizes[b]);
      J_ptr.push_back(J[b].data());
    }
    double r = 0.0;
    ASSERT_TRUE(cf->Evaluate(blocks, &r, J_ptr.data()));
    EXPECT_NEAR(row.r, r, kTol);
    EXPECT_NEAR(o.range_m - PredictRange(x, opt.bias, log.meta.tag_offset_B_m, o), r * kSigma, kTol);
    int n_entries = 0;
    for (int b = 0; b < 6; ++b) {
      ASSERT_TRUE(col.count(blocks[b])) << "block " << b << " not free";
      for (int k = 0; k < sizes[b]; ++k, ++n_entries) {
        EXPECT_NEAR(analytic[col[blocks[b]] + k], J[b][k], kTol) << "block " << b << " entry " << k;
      }
    }
    EXPECT_EQ(row.n, n_entries);
  }
}

// GIVEN ranges made exactly by the model from known anchors and a known
// shared bias (no noise), priors 20 cm off
// WHEN the problem is solved
// THEN the solver lands on the truth: the residuals vanish, so the only
// error left is the convergence tolerance (1e-10 relative cost change and
// step): 1e-6 m is far above it and far below any physical scale.
TEST(SurveyProblem, SolvesNoiseFreeRangesToTheTruth) {
  estimation::Rng rng(7);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * rng.Uniform(); };
  io::FlightLog log;
  const std::vector<Eigen::Vector3d> truth = {{3, 3, 0}, {-3, 3, 2.5}, {-3, -3, 0.2}, {3, -3, 2.4}};
  for (int a = 0; a < 4; ++a) log.anchors.push_back({a, truth[a] + Eigen::Vector3d(0.2, -0.2, 0.1), 0.3});
  constexpr double kBias = 0.07;  // [m]
  std::vector<RangeObservation> obs;
  for (int i = 0; i < 400; ++i) {
    RangeObservation o;
    o.anchor = i % 4;
    o.p_WB = {uniform(-1.5, 1.5), uniform(-1.5, 1.5), uniform(0.5, 2.0)};
    o.range_m = (o.p_WB - truth[o.anchor]).norm() + kBias;
    obs.push_back(o);
  }
  SurveyParameters x;
  for (const auto& a : log.anchors) x.p_WA.push_back(a.p_WA);
  x.bias.assign(4, 0.0);
  x.c_A.assign(4, AnisotropyCoefficients::Zero());
  x.P_A.assign(4, AnisotropyProjection::Zero());
  x.m_T.assign(4, TagHarmonicMean::Zero());
  SurveyOptions opt;
  opt.estimate_tag_offset = false;
  opt.anchor_prior_sigma_scale = 0.0;  // no prior to pull the estimate off the truth
  const SurveyProblem problem(log, opt, obs, 0.05);
  const SolveOutcome out = problem.Solve(x, 100);
  ASSERT_TRUE(out.usable) << out.summary;
  constexpr double kTol = 1e-6;  // [m]
  for (int a = 0; a < 4; ++a) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(x.p_WA[a][k], truth[a][k], kTol) << "anchor " << a;
  }
  EXPECT_NEAR(x.bias[0], kBias, kTol);
}

}  // namespace
}  // namespace quadsmc::calibration
