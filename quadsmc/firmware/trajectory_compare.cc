#include "quadsmc/firmware/trajectory_compare.h"

#include <algorithm>

#include <Eigen/Geometry>

namespace quadsmc::firmware {

TrajectoryDeviation CompareTrajectories(const SimulationResult& a, const SimulationResult& b) {
  TrajectoryDeviation d;
  const std::size_t n = std::min(a.log.size(), b.log.size());
  d.same_length = a.log.size() == b.log.size();
  for (std::size_t i = 0; i < n; ++i) {
    const LogRow& ra = a.log[i];
    const LogRow& rb = b.log[i];
    d.max_position_m = std::max(d.max_position_m, (ra.p_WB - rb.p_WB).norm());
    const Eigen::Quaterniond qa(ra.q_WB[0], ra.q_WB[1], ra.q_WB[2], ra.q_WB[3]);
    const Eigen::Quaterniond qb(rb.q_WB[0], rb.q_WB[1], rb.q_WB[2], rb.q_WB[3]);
    d.max_attitude_rad = std::max(d.max_attitude_rad, qa.angularDistance(qb));
  }
  d.rows_compared = static_cast<long>(n);
  return d;
}

}  // namespace quadsmc::firmware
