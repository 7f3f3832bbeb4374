// The C++ cascade fed with the state rounded to float32: the perturbation that
// merely representing the controller's inputs in float32 causes. Its distance
// from the plain C++ run measures how strongly the closed loop amplifies
// float32-sized errors on a scenario, which sets the SIL tolerance (docs/export.md).
#pragma once

#include "quadsmc/core/cascade_controller.h"

namespace quadsmc::firmware {

/// Cascade is a CascadeController<Law> (any law).
template <class Cascade>
class RoundedInputCascade {
 public:
  using Memory = typename Cascade::Memory;
  explicit RoundedInputCascade(const Cascade& c) : c_(c) {}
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
  CascadeCommand InnerStep(double t, const RigidBodyState& x, Memory* m) const {
    return c_.InnerStep(t, Round(x), m);
  }

 private:
  const Cascade c_;
};

}  // namespace quadsmc::firmware
