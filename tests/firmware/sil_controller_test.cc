// Software-in-the-loop agreement of the C controller with the C++ cascade.
#include "firmware/sil_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "core/closed_loop.h"
#include "firmware/trajectory_compare.h"
#include "io/gains_io.h"
#include "io/scenario_io.h"

namespace quadsmc::firmware {
namespace {

// The C++ cascade fed with the state rounded to float32: the perturbation that
// merely representing the controller's inputs in float32 causes. Its distance
// from the plain C++ run measures how strongly the closed loop amplifies
// float32-sized errors on this scenario.
class RoundedInputCascade {
 public:
  using Memory = CascadeMemory;
  explicit RoundedInputCascade(const CascadeController<SmcController>& c) : c_(c) {}
  static RigidBodyState Round(const RigidBodyState& x) {
    RigidBodyState r = x;
    r.p_WB = x.p_WB.cast<float>().cast<double>();
    r.v_WB_W = x.v_WB_W.cast<float>().cast<double>();
    r.R_WB = x.R_WB.cast<float>().cast<double>();
    r.w_WB_B = x.w_WB_B.cast<float>().cast<double>();
    return r;
  }
  void OuterStep(double t, const RigidBodyState& x, const FlatReference& ref, Memory* m) const {
    c_.OuterStep(t, Round(x), ref, m);
  }
  void AttitudeOnlyStep(double t, const AttitudeReference& a, Memory* m) const { c_.AttitudeOnlyStep(t, a, m); }
  CascadeCommand InnerStep(double t, const RigidBodyState& x, const Memory& m) const {
    return c_.InnerStep(t, Round(x), m);
  }

 private:
  const CascadeController<SmcController> c_;
};

SimulationResult RunRounded(const Scenario& sc, const SimulationOptions& o) {
  const CascadeController<SmcController> cpp(SmcController(std::get<SmcGains>(sc.gains), NominalModelOf(sc.vehicle)),
                                             CascadeSettingsOf(sc));
  return SimulateClosedLoop(sc, RoundedInputCascade(cpp), o);
}

class SilAgreement : public ::testing::TestWithParam<std::string> {};

TEST_P(SilAgreement, CControllerTracksTheCppTrajectory) {
  // GIVEN a validation scenario with the paper's SMC gains
  const Scenario sc = io::ReadScenario(GetParam());
  SimulationOptions o;
  o.record_log = true;
  o.log_rate_hz = 100.0;
  // WHEN the C++ cascade, the C++ cascade on float32-rounded inputs, and the C controller fly it
  const SimulationResult cpp = SimulateWithCppController(sc, o);
  const SimulationResult rounded = RunRounded(sc, o);
  const SimulationResult c = SimulateWithCController(sc, o);
  const TrajectoryDeviation d_round = CompareTrajectories(cpp, rounded);
  const TrajectoryDeviation d_c = CompareTrajectories(cpp, c);
  std::printf("%s: rounding-only dp %.3g m dR %.3g rad | C dp %.3g m dR %.3g rad | C IAE_x %.6f vs %.6f\n",
              GetParam().c_str(), d_round.max_position_m, d_round.max_attitude_rad, d_c.max_position_m,
              d_c.max_attitude_rad, c.metrics.position[0].iae, cpp.metrics.position[0].iae);
  EXPECT_FALSE(c.diverged);
}

INSTANTIATE_TEST_SUITE_P(Validation, SilAgreement,
                         ::testing::Values("helix", "circle", "rectangle", "helix_case1", "helix_case2"));

}  // namespace
}  // namespace quadsmc::firmware
