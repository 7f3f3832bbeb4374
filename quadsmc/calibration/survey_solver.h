// The survey's least-squares problem and its solver: ranges with their
// reference poses, the unknowns, the whitened residual of one range with its
// analytic Jacobian, and a Levenberg-Marquardt solver on the normal equations
// accumulated range by range (docs/calibration.md, "Survey calibration").
//
// The unknowns are few (3 per anchor, the biases, the scale, the tag offset
// correction and the anisotropy coefficients: at most a few dozen), the
// ranges many. The normal equations J^T W J are therefore built one range at
// a time and never the Jacobian itself: the memory of a solve is that of the
// observations plus one dim x dim matrix, whatever the length of the log.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "quadsmc/calibration/range_residuals.h"
#include "quadsmc/calibration/survey_calibration.h"
#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

/// A range with the reference pose of B at its time stamp (80 bytes: a
/// long log holds millions of them).
struct RangeObservation {
  int anchor{};   ///< index into log.anchors
  int uwb_row{};  ///< index into log.uwb (its time and uwb.csv line)
  Eigen::Vector3d p_WB{Eigen::Vector3d::Zero()};
  Eigen::Quaterniond q_WB{Eigen::Quaterniond::Identity()};  ///< body to world, unit
  double range_m{};                                         ///< [m]
  Eigen::Matrix3d R_WB() const { return q_WB.toRotationMatrix(); }
};

/// The unknowns of the range model (every block, estimated or not).
struct SurveyParameters {
  std::vector<Eigen::Vector3d> p_WA;  ///< [m]
  std::vector<double> bias;           ///< [m] one per anchor; with kShared all ranges use bias[0]
  double scale{0.0};
  Eigen::Vector3d dtag_B{Eigen::Vector3d::Zero()};  ///< [m]
  /// Antenna anisotropy coefficients [m] (zero and constant unless estimated).
  std::vector<AnisotropyCoefficients> c_A;
  TagAnisotropyCoefficients c_T{TagAnisotropyCoefficients::Zero()};
  /// Not estimated: each anchor's projection of its basis (part of the
  /// model's definition, fixed from the priors before any solve).
  std::vector<AnisotropyProjection> P_A;
  /// Not estimated: each anchor's TagHarmonicMean (fixed from the priors).
  std::vector<TagHarmonicMean> m_T;
};

/// Model range of one observation [m]: (1 + s) d + b + AnisotropyBias.
double PredictRange(const SurveyParameters& x, BiasModel bias, const Eigen::Vector3d& tag_offset_B,
                    const RangeObservation& o);

/// Whitened residual of one range and its non-zero Jacobian entries.
struct RangeRow {
  static constexpr int kMaxEntries = 3 + 1 + 1 + 3 + kAnisotropyTerms + kTagAnisotropyTerms;
  double r{};  ///< (rho_meas - rho_model) / sigma [1]
  int n{};     ///< number of entries used
  std::array<int, kMaxEntries> col{};
  std::array<double, kMaxEntries> J{};
};

struct SolveOutcome {
  std::string summary;
  bool usable{};
  int iterations{};
};

/// The survey problem of one range model at one range sigma: which blocks
/// are free (their columns), the priors, the robust loss.
class SurveyProblem {
 public:
  /// The model is opt's (bias, estimate_scale, estimate_tag_offset,
  /// estimate_anisotropy, anisotropy_anchor_field and the priors); an anchor
  /// without ranges in `obs`, or with prior sigma 0, is held at its value.
  SurveyProblem(const io::FlightLog& log, const SurveyOptions& opt, const std::vector<RangeObservation>& obs,
                double sigma);

  int Dim() const { return dim_; }
  double Sigma() const { return sigma_; }

  /// The residual of range o at x with its Jacobian in the free columns.
  RangeRow Row(const SurveyParameters& x, const RangeObservation& o) const;

  /// IRLS weight rho'(r^2) of the robust loss at whitened residual r.
  double RobustWeight(double r) const;
  /// The robust cost 0.5 rho(r^2) of one whitened residual.
  double RobustCost(double r) const;

  /// Adds the priors' 0.5 |r|^2 to *cost, J^T J to H and J^T r to g (all
  /// priors are linear with unit weight); H, g may be null.
  void AddPriors(const SurveyParameters& x, double* cost, Eigen::MatrixXd* H, Eigen::VectorXd* g) const;

  /// x + dx over the free columns.
  void Step(const Eigen::VectorXd& dx, SurveyParameters& x) const;
  /// Norm of the free parameters.
  double FreeNorm(const SurveyParameters& x) const;

  /// Minimises the robust cost from x (Levenberg-Marquardt on the normal
  /// equations; stops at a relative cost change below 1e-10, a step below
  /// 1e-10 of |x|, or max_iterations).
  SolveOutcome Solve(SurveyParameters& x, int max_iterations) const;

  /// Covariance column of each free block, keyed by the block's address in
  /// x (x must outlive the use of the map).
  std::vector<std::pair<const double*, int>> FreeBlocks(const SurveyParameters& x) const;

  /// Column of the first entry of anchor a's position (-1 when held).
  int AnchorColumn(int a) const { return anchor_col_[a]; }

 private:
  struct Normal {
    double cost{};
    Eigen::MatrixXd H;
    Eigen::VectorXd g;
  };
  Normal Accumulate(const SurveyParameters& x) const;

  const io::FlightLog& log_;
  const std::vector<RangeObservation>& obs_;
  const SurveyOptions opt_;
  const double sigma_;
  int dim_{};
  std::vector<int> anchor_col_, bias_col_, c_A_col_;
  int scale_col_{-1}, dtag_col_{-1}, c_T_col_{-1};
};

/// Sums w J^T J and w J^T r of range rows in slots (one per anchor, or per
/// anchor and fold) whose rows share their columns: every row of one anchor
/// has the same free columns, so a slot is a small dense matrix, and the sum
/// is scattered into the full normal equations once.
class NormalAccumulator {
 public:
  explicit NormalAccumulator(int n_slots) : slots_(n_slots) {}
  /// Adds w J^T J and w J^T r of `row` to `slot` (all rows of a slot must
  /// have the same columns).
  void Add(int slot, const RangeRow& row, double w);
  /// Adds the sum of `slot` to H (lower triangle) and g.
  void AddSlotTo(int slot, Eigen::MatrixXd& H, Eigen::VectorXd& g) const;
  /// Adds every slot to H (lower triangle) and g.
  void AddTo(Eigen::MatrixXd& H, Eigen::VectorXd& g) const;

 private:
  struct Slot {
    int n{-1};
    std::array<int, RangeRow::kMaxEntries> col{};
    Eigen::Matrix<double, RangeRow::kMaxEntries, RangeRow::kMaxEntries> H{
        Eigen::Matrix<double, RangeRow::kMaxEntries, RangeRow::kMaxEntries>::Zero()};
    Eigen::Matrix<double, RangeRow::kMaxEntries, 1> g{Eigen::Matrix<double, RangeRow::kMaxEntries, 1>::Zero()};
  };
  std::vector<Slot> slots_;
};

}  // namespace quadsmc::calibration
