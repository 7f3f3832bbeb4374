#include "quadsmc/core/controller_types.h"

namespace quadsmc {

AttitudeReference ReexpressRates(const AttitudeReference& ff, const Mat3d& R_WD) {
  const Mat3d R_DF = R_WD.transpose() * ff.R_WD;
  return AttitudeReference{R_WD, R_DF * ff.w_WD_D, R_DF * ff.dw_WD_D};
}

}  // namespace quadsmc
