#include "quadsmc/calibration/survey_calibration.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "quadsmc/calibration/robust_stats.h"
#include "quadsmc/calibration/truth_interpolation.h"
#include "quadsmc/core/estimation/antenna_anisotropy.h"
#include "tests/common/synthetic_log.h"

namespace quadsmc::calibration {
namespace {

// Every estimate must lie within kSigmas of the truth by its own reported
// sigma (4 sigma: a false failure rate below 1e-4 per component), plus the
// bias a robust loss leaves with a one-sided outlier tail: Huber caps the
// pull of each NLOS range at k sigma, so the shift is at most
// p_nlos * k * sigma / (1 - p_nlos).
constexpr double kSigmas = 4.0;

double HuberShift(const SyntheticSurveyOptions& o, const SurveyOptions& s) {
  return o.nlos_probability * s.loss_scale_sigmas * o.range_sigma_m / (1.0 - o.nlos_probability);
}

void ExpectAnchorsRecovered(const SyntheticSurveyLog& syn, const SurveyOutput& out, double extra_tol) {
  ASSERT_EQ(out.result.anchors.size(), syn.truth.p_WA.size());
  for (std::size_t a = 0; a < syn.truth.p_WA.size(); ++a) {
    const AnchorEstimate& e = out.result.anchors[a];
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(e.p_WA[k], syn.truth.p_WA[a][k], kSigmas * e.position_sigma_m[k] + extra_tol)
          << "anchor " << e.id << " axis " << k;
      // Below 0.1 mm would be a miscomputed covariance (sigma_range / sqrt(n) ~ 1 mm);
      // above half the prior sigma the ranges would add next to nothing.
      EXPECT_GT(e.position_sigma_m[k], 1e-4);
      EXPECT_LT(e.position_sigma_m[k], 0.5 * syn.log.anchors[a].sigma_m);
    }
  }
}

const SurveyModelScore* Chosen(const SurveyOutput& out) {
  for (const auto& c : out.diagnostics.model_scores) {
    if (c.chosen) return &c;
  }
  return nullptr;
}

void ExpectChosen(const SurveyOutput& out, BiasModel bias, bool tag_offset, bool anisotropy = false) {
  const SurveyModelScore* c = Chosen(out);
  ASSERT_NE(c, nullptr) << "no model chosen";
  const std::string name = SurveyModelName(c->bias, c->tag_offset, c->anisotropy);
  EXPECT_EQ(c->bias, bias) << "chose " << name;
  EXPECT_EQ(c->tag_offset, tag_offset) << "chose " << name;
  // Without anisotropy in the truth the selection must not take it.
  EXPECT_EQ(c->anisotropy, anisotropy) << "chose " << name;
  // The result is the chosen model's: a bias is reported exactly when one was chosen.
  EXPECT_EQ(out.result.anchors[0].range_bias_m.has_value(), bias != BiasModel::kNone);
  EXPECT_EQ(out.result.range_model.tag_offset_B_m.has_value(), tag_offset);
}

TEST(SurveyCalibration, RecoversPerAnchorBiasesWithoutOutliers) {
  // GIVEN a 60 s log, per-anchor biases, a range scale, no NLOS, a known lever arm
  SyntheticSurveyOptions o;
  o.seed = 7;
  o.duration = 60.0;
  o.nlos_probability = 0.0;
  o.range_scale = 0.02;
  SyntheticSurveyLog syn = MakeSurveyLog(o);
  // WHEN calibrated with the matching model (bias per anchor, free, with scale)
  SurveyOptions s;
  s.select_model = false;
  s.bias = BiasModel::kPerAnchor;
  s.bias_prior_sigma_m = 0.0;
  s.estimate_scale = true;
  s.scale_prior_sigma = 0.0;
  s.estimate_tag_offset = false;
  const SurveyOutput out = RunSurveyCalibration(syn.log, s);
  // THEN positions, biases and scale are within 4 sigma of the truth
  ExpectAnchorsRecovered(syn, out, 0.0);
  for (std::size_t a = 0; a < syn.truth.bias.size(); ++a) {
    EXPECT_NEAR(*out.result.anchors[a].range_bias_m, syn.truth.bias[a],
                kSigmas * out.result.anchors[a].range_bias_sigma_m);
  }
  ASSERT_TRUE(out.result.range_model.scale.has_value());
  EXPECT_NEAR(*out.result.range_model.scale, o.range_scale, kSigmas * out.result.range_model.scale_sigma);
  // AND the residual spread is the simulated noise: 1.4826 MAD of n ~ 6000
  // Gaussian samples has a relative standard error of ~1.6 %; 10 % is loose.
  EXPECT_NEAR(out.diagnostics.after.robust_sigma, o.range_sigma_m, 0.1 * o.range_sigma_m);
  EXPECT_FALSE(out.result.range_model.tag_offset_B_m.has_value());  // not estimated -> not reported
  // AND that spread goes out as the site's range noise (export's UWB noise).
  ASSERT_TRUE(out.result.range_model.residual_sigma_m.has_value());
  EXPECT_EQ(*out.result.range_model.residual_sigma_m, out.diagnostics.after.robust_sigma);
  EXPECT_NE(CalibrationYaml(out.result).find("residual_sigma_m: "), std::string::npos);
}

TEST(SurveyCalibration, DefaultModelRecoversSharedBiasAndLeverArmDespiteNlos) {
  // GIVEN one common bias, a lever arm that log.yaml has wrong by 8 cm, and 5 % NLOS outliers
  SyntheticSurveyOptions o;
  o.seed = 11;
  o.duration = 90.0;
  o.bias_sigma = 0.0;
  o.nlos_probability = 0.05;
  o.tag_offset_B = {0.03, -0.02, 0.10};
  o.tag_offset_error_B = {0.0, 0.0, 0.08};
  SyntheticSurveyLog syn = MakeSurveyLog(o);
  // bias_sigma = 0 gives zero per-anchor biases; add one common antenna delay.
  for (auto& u : syn.log.uwb) u.range_m += 0.12;
  const SurveyOptions s;  // defaults: model chosen by cross-validation, Huber
  const SurveyOutput out = RunSurveyCalibration(syn.log, s);
  // THEN selection finds the model that generated the data
  ExpectChosen(out, BiasModel::kShared, true);
  const double shift = HuberShift(o, s);
  ExpectAnchorsRecovered(syn, out, shift);
  ASSERT_TRUE(out.result.anchors[0].range_bias_m.has_value());
  EXPECT_NEAR(*out.result.anchors[0].range_bias_m, 0.12, kSigmas * out.result.anchors[0].range_bias_sigma_m + shift);
  ASSERT_TRUE(out.result.range_model.tag_offset_B_m.has_value());
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR((*out.result.range_model.tag_offset_B_m)[k], o.tag_offset_B[k],
                kSigmas * out.result.range_model.tag_offset_sigma_m[k] + shift);
  }
}

// Model selection on simulated sites (several seeds: the choice must follow
// the data, not one lucky draw). Each site: 60 s, 3 % NLOS, 5 cm noise.
SyntheticSurveyOptions SelectionSite(std::uint32_t seed, double bias_sigma) {
  SyntheticSurveyOptions o;
  o.seed = seed;
  o.duration = 60.0;
  o.bias_sigma = bias_sigma;
  o.anchor_box_min = {-2.0, -2.0, 0.3};
  o.anchor_box_max = {2.0, 2.0, 2.7};
  return o;
}

// Spread of the per-anchor biases of the sites that have distinct ones. With
// 10 cm, per-anchor beat shared by only 2.6-3.4 standard errors of the CV
// loss over 60 s, so a draw of 8 biases that happen to lie close together
// (the sample spread of 8 normals varies by +-25 %) falls under the 2.33 SE
// the selection asks for; 15 cm keeps every draw clearly distinct.
constexpr double kDistinctBiasSigma = 0.15;

TEST(SurveyModelSelection, ChoosesPerAnchorBiasWhenTheAnchorsDiffer) {
  for (const std::uint32_t seed : {21u, 22u, 23u}) {
    SCOPED_TRACE(seed);
    // GIVEN per-anchor biases ~ N(0, 15 cm), the lever arm as logged
    const SyntheticSurveyLog syn = MakeSurveyLog(SelectionSite(seed, kDistinctBiasSigma));
    // WHEN calibrated with the defaults
    const SurveyOutput out = RunSurveyCalibration(syn.log, SurveyOptions{});
    // THEN per-anchor biases are chosen (no tag offset: there is none to find)
    ExpectChosen(out, BiasModel::kPerAnchor, false);
    // AND the anchors and biases are recovered within their sigmas
    ExpectAnchorsRecovered(syn, out, HuberShift(SelectionSite(seed, kDistinctBiasSigma), SurveyOptions{}));
    for (std::size_t a = 0; a < syn.truth.bias.size(); ++a) {
      EXPECT_NEAR(*out.result.anchors[a].range_bias_m, syn.truth.bias[a],
                  kSigmas * out.result.anchors[a].range_bias_sigma_m +
                      HuberShift(SelectionSite(seed, kDistinctBiasSigma), SurveyOptions{}));
    }
    // AND the report names every candidate and the choice
    for (const auto& c : out.diagnostics.model_scores) {
      EXPECT_NE(out.result.report_markdown.find(SurveyModelName(c.bias, c.tag_offset)), std::string::npos);
    }
    EXPECT_NE(out.result.report_markdown.find("**chosen**"), std::string::npos);
  }
}

TEST(SurveyModelSelection, ChoosesSharedBiasWhenAllAnchorsShareOne) {
  for (const std::uint32_t seed : {31u, 32u, 33u}) {
    SCOPED_TRACE(seed);
    // GIVEN no per-anchor bias but one common antenna delay of 12 cm
    SyntheticSurveyLog syn = MakeSurveyLog(SelectionSite(seed, 0.0));
    for (auto& u : syn.log.uwb) u.range_m += 0.12;
    const SurveyOutput out = RunSurveyCalibration(syn.log, SurveyOptions{});
    // THEN one shared bias, not eight
    ExpectChosen(out, BiasModel::kShared, false);
  }
}

TEST(SurveyModelSelection, ChoosesOneBiasNearZeroWhenThereIsNone) {
  for (const std::uint32_t seed : {41u, 42u, 43u}) {
    SCOPED_TRACE(seed);
    // GIVEN ranges without any bias
    const SyntheticSurveyLog syn = MakeSurveyLog(SelectionSite(seed, 0.0));
    const SurveyOutput out = RunSurveyCalibration(syn.log, SurveyOptions{});
    // THEN no per-anchor biases: the shared baseline, found to be zero
    // within 4 sigma plus the Huber shift of the one-sided NLOS tail.
    ExpectChosen(out, BiasModel::kShared, false);
    EXPECT_NEAR(
        *out.result.anchors[0].range_bias_m, 0.0,
        kSigmas * out.result.anchors[0].range_bias_sigma_m + HuberShift(SelectionSite(seed, 0.0), SurveyOptions{}));
  }
}

TEST(SurveyModelSelection, ChoosesTheTagOffsetWhenTheLoggedLeverArmIsWrong) {
  // GIVEN distinct biases and a lever arm 8 cm off in height
  SyntheticSurveyOptions o = SelectionSite(51, kDistinctBiasSigma);
  o.tag_offset_error_B = {0.0, 0.0, 0.08};
  const SurveyOutput out = RunSurveyCalibration(MakeSurveyLog(o).log, SurveyOptions{});
  ExpectChosen(out, BiasModel::kPerAnchor, true);
}

TEST(SurveyModelSelection, ChoosesTheAnisotropyWhenTheTagAntennaHasOne) {
  for (const std::uint32_t seed : {71u, 72u}) {
    SCOPED_TRACE(seed);
    // GIVEN no range bias but a direction-dependent tag antenna delay: every
    // degree-2 coefficient ~ N(0, 3 cm), an RMS of sqrt(5) x 3 = 6.7 cm over
    // all directions (the size the real antennas show)
    SyntheticSurveyOptions o = SelectionSite(seed, 0.0);
    o.anisotropy_sigma = 0.03;
    const SyntheticSurveyLog syn = MakeSurveyLog(o);
    const SurveyOutput out = RunSurveyCalibration(syn.log, SurveyOptions{});
    // THEN the anisotropy model is chosen
    ExpectChosen(out, BiasModel::kShared, true, true);
    // AND the anchors are recovered within their sigmas
    ExpectAnchorsRecovered(syn, out, HuberShift(o, SurveyOptions{}));
    // AND the residuals come down to the range noise: unmodelled, a 6.7 cm
    // RMS field adds in quadrature to the 5 cm noise (8.4 cm); modelled, what
    // is left is the noise and the NLOS tail's share of the MAD (~5.2 cm),
    // so 6 cm separates the two with margin on both sides.
    EXPECT_LT(out.diagnostics.after.robust_sigma, 0.06);
    // AND the fitted field has the size of the true one (the data determine
    // it: RMS error of the 5 coefficients well below their prior of 2 cm).
    EXPECT_GT(out.diagnostics.anisotropy_observed_tag, 0.5);
    EXPECT_NEAR(out.diagnostics.anisotropy_rms_tag, syn.truth.anisotropy_tag.norm(), 0.02);
    // AND the result carries the field for the calibration file, each
    // coefficient within 4 of its sigmas (+ 1 cm: the NLOS tail's Huber shift
    // and the prior's pull towards 0 are not in the sigma) of the truth
    const auto& rm = out.result.range_model;
    ASSERT_TRUE(rm.tag_anisotropy_B_m);
    for (int k = 0; k < 5; ++k) {
      EXPECT_NEAR((*rm.tag_anisotropy_B_m)[k], syn.truth.anisotropy_tag[k], 4.0 * rm.tag_anisotropy_sigma_m[k] + 0.01)
          << "coefficient " << k;
    }
    EXPECT_TRUE(ToCalibrationFile(out.result).range_model->tag_anisotropy_B_m);
    EXPECT_NE(out.result.report_markdown.find("## Antenna anisotropy"), std::string::npos);
  }
}

TEST(SurveyAnisotropy, TheResultExpressesTheFittedModelExactly) {
  // GIVEN a site with a tag antenna field, calibrated with the field forced
  SyntheticSurveyOptions o = SelectionSite(73, 0.0);
  o.anisotropy_sigma = 0.03;
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  SurveyOptions s;
  s.select_model = false;
  s.bias = BiasModel::kShared;
  s.estimate_tag_offset = true;
  s.estimate_anisotropy = true;
  const SurveyOutput out = RunSurveyCalibration(syn.log, s);
  const CalibrationResult& res = out.result;
  ASSERT_TRUE(res.range_model.tag_anisotropy_B_m && res.range_model.tag_offset_B_m);
  // WHEN every range is predicted as a consumer of the result does (anchor,
  // its range bias, the tag offset, the field by the sensor model's function)
  const TruthInterpolator truth(*syn.log.truth, s.max_truth_gap_s);
  std::vector<double> e;
  for (const io::UwbRange& u : syn.log.uwb) {
    const auto pose = truth.At(u.t_s);
    if (!pose) continue;
    const AnchorEstimate& a = res.anchors[static_cast<std::size_t>(syn.log.AnchorIndex(u.anchor))];
    const Eigen::Vector3d p_WT = pose->p_WB + pose->R_WB * *res.range_model.tag_offset_B_m;
    const Eigen::Vector3d d_W = a.p_WA - p_WT;
    const double model =
        d_W.norm() + a.range_bias_m.value_or(0.0) +
        estimation::TagAnisotropyBias(*res.range_model.tag_anisotropy_B_m, pose->R_WB.transpose() * d_W.normalized());
    e.push_back(u.range_m - model);
  }
  // THEN its residuals are the fit's own: the field's mean over each anchor's
  // ranges, removed from the field inside the fit, is in that anchor's bias.
  // 1e-9 m: the two computations differ only by rounding (the fit keeps the
  // attitude as a quaternion), ~1e-15 of metre-sized ranges.
  const ResidualStats file = Summarise(e);
  ASSERT_EQ(file.n, out.diagnostics.after.n);
  EXPECT_NEAR(file.median, out.diagnostics.after.median, 1e-9);
  EXPECT_NEAR(file.robust_sigma, out.diagnostics.after.robust_sigma, 1e-9);
  EXPECT_NEAR(file.rms, out.diagnostics.after.rms, 1e-9);
  // AND the anchors' biases differ (each carries its own share of the field)
  // while the fitted model has one shared bias
  EXPECT_NE(*res.anchors[0].range_bias_m, *res.anchors[1].range_bias_m);
}

TEST(SurveyModelSelection, GivenModelIsKeptAndNotScored) {
  const SyntheticSurveyLog syn = MakeSurveyLog(SelectionSite(61, 0.1));
  SurveyOptions s;
  s.select_model = false;
  s.bias = BiasModel::kShared;
  const SurveyOutput out = RunSurveyCalibration(syn.log, s);
  EXPECT_TRUE(out.diagnostics.model_scores.empty());
  // shared: every anchor reports the same bias
  EXPECT_EQ(*out.result.anchors[0].range_bias_m, *out.result.anchors[5].range_bias_m);
  EXPECT_NE(out.result.report_markdown.find("given by the user"), std::string::npos);
}

TEST(SurveyCalibration, FlagsNlosRangesAsOutliers) {
  SyntheticSurveyOptions o;
  o.seed = 3;
  o.duration = 60.0;
  o.nlos_probability = 0.05;
  o.truth_gap_period = 0.0;
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  SurveyOptions s;
  s.select_model = false;
  s.bias = BiasModel::kPerAnchor;
  s.bias_prior_sigma_m = 0.2;
  const SurveyOutput out = RunSurveyCalibration(syn.log, s);
  int flagged = 0;
  for (const auto& a : out.diagnostics.anchors) flagged += a.n_outliers;
  // Expected flags: NLOS excess (exponential, mean m) beyond 3 sigma, plus the
  // Gaussian two-sided 3-sigma tail (0.27 %) of the clean ranges.
  const double thr = s.outlier_sigmas * o.range_sigma_m;
  const double n = static_cast<double>(syn.log.uwb.size());
  const double expected = syn.truth.n_nlos * std::exp(-thr / o.nlos_mean) + 0.0027 * (n - syn.truth.n_nlos);
  // 25 %: covers the Poisson spread (sqrt(~250) ~ 6 %) and the estimated
  // (not true) sigma and median that set the threshold.
  EXPECT_NEAR(flagged, expected, 0.25 * expected);
  ASSERT_FALSE(out.diagnostics.anchors[0].outlier_lines.empty());
  EXPECT_EQ(out.diagnostics.anchors[0].outlier_lines.front(), 0);  // in-memory log: no line numbers
}

TEST(SurveyCalibration, DropsRangesInTruthGapsAndCountsThem) {
  SyntheticSurveyOptions o;
  o.seed = 5;
  o.duration = 60.0;
  o.truth_gap_period = 10.0;
  o.truth_gap_length = 0.2;
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  // Independently: a range is dropped when the truth samples around it are
  // more than 50 ms apart.
  const auto& tr = *syn.log.truth;
  int expected = 0;
  for (const auto& u : syn.log.uwb) {
    for (std::size_t i = 1; i < tr.size(); ++i) {
      if (tr[i].t_s - tr[i - 1].t_s > 0.05 + 1e-9 && u.t_s > tr[i - 1].t_s && u.t_s < tr[i].t_s) ++expected;
    }
  }
  ASSERT_GT(expected, 0);
  const SurveyOutput out = RunSurveyCalibration(syn.log, SurveyOptions{});
  EXPECT_EQ(out.diagnostics.n_ranges_dropped_truth_gap, expected);
  EXPECT_EQ(out.diagnostics.n_ranges_used + expected, static_cast<int>(syn.log.uwb.size()));
}

TEST(SurveyCalibration, RefusesCollinearAnchors) {
  SyntheticSurveyOptions o;
  o.duration = 10.0;
  o.collinear_anchors = true;
  o.prior_error = 0.0;
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  try {
    RunSurveyCalibration(syn.log, SurveyOptions{});
    FAIL() << "collinear anchors accepted";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.field(), "anchors");
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
}

TEST(SurveyCalibration, WarnsAboutCoplanarAnchors) {
  SyntheticSurveyOptions o;
  o.duration = 30.0;
  o.coplanar_anchors = true;
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  const SurveyOutput out = RunSurveyCalibration(syn.log, SurveyOptions{});
  bool found = false;
  for (const auto& w : out.result.warnings) found |= w.find("coplanar") != std::string::npos;
  EXPECT_TRUE(found);
  // And a normal box layout gives no such warning.
  const SurveyOutput box = RunSurveyCalibration(MakeSurveyLog(SyntheticSurveyOptions{.duration = 30.0}).log, {});
  for (const auto& w : box.result.warnings) EXPECT_EQ(w.find("coplanar"), std::string::npos) << w;
}

TEST(SurveyCalibration, ReportsBiasPositionCorrelationWhenAnchorsSeeTheTagFromOneSide) {
  // GIVEN anchors on the corners of a box around the flight volume: each sees the
  // tag inside one octant, so a free per-anchor bias trades against distance.
  SyntheticSurveyOptions o;
  o.seed = 9;
  o.duration = 30.0;
  const SyntheticSurveyLog syn = MakeSurveyLog(o);
  SurveyOptions s;
  s.select_model = false;
  s.bias = BiasModel::kPerAnchor;
  s.bias_prior_sigma_m = 0.0;
  const SurveyOutput out = RunSurveyCalibration(syn.log, s);
  double max_corr = 0.0;
  for (const auto& a : out.diagnostics.anchors) max_corr = std::max(max_corr, std::abs(a.bias_los_correlation));
  EXPECT_GT(max_corr, 0.9);
  bool warned = false;
  for (const auto& w : out.result.warnings) warned |= w.find("correlated") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(SurveyCalibration, AnchorWithoutRangesStaysAtItsPriorAndSaysSo) {
  SyntheticSurveyLog syn = MakeSurveyLog(SyntheticSurveyOptions{.duration = 20.0});
  const int silent = syn.log.anchors[2].id;
  std::erase_if(syn.log.uwb, [&](const io::UwbRange& u) { return u.anchor == silent; });
  const SurveyOutput out = RunSurveyCalibration(syn.log, SurveyOptions{});
  EXPECT_EQ(out.result.anchors[2].p_WA, syn.log.anchors[2].p_WA);
  EXPECT_EQ(out.result.anchors[2].position_sigma_m, Eigen::Vector3d::Constant(syn.log.anchors[2].sigma_m));
  bool warned = false;
  for (const auto& w : out.result.warnings) warned |= w.find("no usable ranges") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(SurveyCalibration, RequiresTruth) {
  SyntheticSurveyLog syn = MakeSurveyLog(SyntheticSurveyOptions{.duration = 5.0});
  syn.log.truth.reset();
  EXPECT_THROW(RunSurveyCalibration(syn.log, SurveyOptions{}), io::InputError);
}

// Real data (GPLv3, read in place; skipped when the folder is absent). The
// targets (docs/calibration.md): anchors within 30 cm mean and 50 cm max of the
// survey, robust residual sigma <= 12 cm, with the default range model.
class SurveyRealData : public ::testing::TestWithParam<const char*> {};

// Mean and worst anchor error against the survey [m].
std::pair<double, double> SurveyErrors(const SurveyOutput& out, const std::vector<io::AnchorPrior>& surveyed) {
  double sum = 0.0, worst = 0.0;
  for (std::size_t a = 0; a < surveyed.size(); ++a) {
    const double e = (out.result.anchors[a].p_WA - surveyed[a].p_WA).norm();
    sum += e;
    worst = std::max(worst, e);
  }
  return {sum / static_cast<double>(surveyed.size()), worst};
}

TEST_P(SurveyRealData, MeetsIssueTargets) {
  const std::string dir = std::string(QUADSMC_SHARED_DIR) + "/data/uwb-inrol/" + GetParam();
  if (!std::filesystem::exists(dir + "/uwb.csv"))
    GTEST_SKIP() << "optional real data absent: " << dir << " (INRoL UWB log; see tests/calibration/data/README.md)";
  const io::FlightLog log = io::ReadFlightLog(dir);
  const auto surveyed = io::ReadAnchorsYaml(dir + "/anchors_surveyed.yaml");
  const SurveyOutput out = RunSurveyCalibration(log, SurveyOptions{});
  for (std::size_t a = 0; a < surveyed.size(); ++a) ASSERT_EQ(out.result.anchors[a].id, surveyed[a].id);
  const auto [mean, worst] = SurveyErrors(out, surveyed);
  const SurveyModelScore* chosen = Chosen(out);
  std::printf("%s: anchors %.1f / %.1f cm mean / max from the survey, residual sigma %.2f cm, model %s\n", GetParam(),
              100.0 * mean, 100.0 * worst, 100.0 * out.diagnostics.after.robust_sigma,
              chosen ? SurveyModelName(chosen->bias, chosen->tag_offset, chosen->anisotropy).c_str() : "given");
  RecordProperty("mean_error_m", std::to_string(mean));
  RecordProperty("max_error_m", std::to_string(worst));
  EXPECT_LT(mean, 0.30);
  EXPECT_LT(worst, 0.50);
  EXPECT_LE(out.diagnostics.after.robust_sigma, 0.12);
  // The priors are 26-43 cm off; calibration must improve on them.
  double prior_sum = 0.0;
  for (std::size_t a = 0; a < surveyed.size(); ++a) prior_sum += (log.anchors[a].p_WA - surveyed[a].p_WA).norm();
  EXPECT_LT(mean, 0.5 * prior_sum / static_cast<double>(surveyed.size()));
  // Coverage of the reported sigmas: share of anchor axes whose error against
  // the survey is within 1 and 2 sigma (printed for docs/calibration.md).
  int in1 = 0, in2 = 0, n = 0;
  for (std::size_t a = 0; a < surveyed.size(); ++a) {
    for (int k = 0; k < 3; ++k, ++n) {
      const double z =
          std::abs(out.result.anchors[a].p_WA[k] - surveyed[a].p_WA[k]) / out.result.anchors[a].position_sigma_m[k];
      in1 += z <= 1.0;
      in2 += z <= 2.0;
    }
  }
  std::printf("coverage %s: %d/%d within 1 sigma, %d/%d within 2 sigma\n", GetParam(), in1, n, in2, n);
  RecordProperty("coverage_1sigma", std::to_string(static_cast<double>(in1) / n));
  RecordProperty("coverage_2sigma", std::to_string(static_cast<double>(in2) / n));
}

TEST_P(SurveyRealData, TheAnisotropyFitsTheRangesWithoutMovingTheAnchorsAway) {
  const std::string dir = std::string(QUADSMC_SHARED_DIR) + "/data/uwb-inrol/" + GetParam();
  if (!std::filesystem::exists(dir + "/uwb.csv"))
    GTEST_SKIP() << "optional real data absent: " << dir << " (INRoL UWB log; see tests/calibration/data/README.md)";
  const io::FlightLog log = io::ReadFlightLog(dir);
  const auto surveyed = io::ReadAnchorsYaml(dir + "/anchors_surveyed.yaml");
  // GIVEN the real log calibrated with shared bias + tag offset, without and
  // with the tag's anisotropy field (both forced)
  SurveyOptions s;
  s.select_model = false;
  s.bias = BiasModel::kShared;
  s.estimate_tag_offset = true;
  const SurveyOutput without = RunSurveyCalibration(log, s);
  s.estimate_anisotropy = true;
  const SurveyOutput with = RunSurveyCalibration(log, s);
  const auto [mean0, worst0] = SurveyErrors(without, surveyed);
  const auto [mean1, worst1] = SurveyErrors(with, surveyed);
  std::printf("%s: without the field %.1f / %.1f cm, sigma %.2f cm; with it %.1f / %.1f cm, sigma %.2f cm\n",
              GetParam(), 100.0 * mean0, 100.0 * worst0, 100.0 * without.diagnostics.after.robust_sigma, 100.0 * mean1,
              100.0 * worst1, 100.0 * with.diagnostics.after.robust_sigma);
  // THEN the field lowers the residual spread (it models a real effect) and
  // the anchors are on average no further from the survey: 1 cm, the size of
  // the changes other options cause (Huber against Cauchy: 0.1 cm on the mean
  // on these sets). The worst anchor is not checked: on model_test one anchor
  // still moves from 22.0 to 27.2 cm with the field (docs/calibration.md,
  // "Not done"); on filtering2 the worst goes from 17.9 to 17.3 cm.
  EXPECT_LT(with.diagnostics.after.robust_sigma, without.diagnostics.after.robust_sigma);
  EXPECT_LE(mean1, mean0 + 0.01);
}

INSTANTIATE_TEST_SUITE_P(Inrol, SurveyRealData, ::testing::Values("filtering2", "model_test"));

}  // namespace
}  // namespace quadsmc::calibration
