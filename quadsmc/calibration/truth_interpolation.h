// Reference pose at arbitrary times from truth.csv: linear in position, SLERP
// in attitude, never across a gap in the reference.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "quadsmc/io/flight_log.h"

namespace quadsmc::calibration {

struct InterpolatedPose {
  Eigen::Vector3d p_WB{Eigen::Vector3d::Zero()};
  Eigen::Matrix3d R_WB{Eigen::Matrix3d::Identity()};
};

/// Interpolates a time-ordered truth sequence. Queries outside it, or inside
/// a gap longer than max_gap [s], give nullopt.
class TruthInterpolator {
 public:
  TruthInterpolator(const std::vector<io::TruthPose>& truth, double max_gap);

  std::optional<InterpolatedPose> At(double t) const;

 private:
  const std::vector<io::TruthPose>& truth_;
  const double max_gap_;  // [s]
};

/// Largest truth gap [s] interpolated across. Motion-capture dropouts are
/// longer than this; bridging them with a straight line would turn the
/// trajectory's curvature into range error (the data READMEs set 50 ms).
inline constexpr double kDefaultMaxTruthGap = 0.05;

}  // namespace quadsmc::calibration
