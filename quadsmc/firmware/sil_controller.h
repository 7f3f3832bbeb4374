// Software-in-the-loop: the exported C controller (quadsmc/firmware/c/quadsmc_control.c)
// behind the FlightController concept of quadsmc/core/closed_loop.h, so that it flies
// in the same plant, disturbances, metrics and log as the C++ cascade.
#pragma once

#include "quadsmc/core/scenario.h"
#include "quadsmc/core/simulator.h"
#include "quadsmc/firmware/c/quadsmc_control.h"

namespace quadsmc::firmware {

/// The C parameter struct for gains of any kind (SMC, PD, PID: the
/// controller_kind says which), a vehicle (the controller's nominal model and
/// mixer) and the cascade timing of a scenario. Values are rounded to float32
/// here, once; the gain struct of the other kind stays zero.
quadsmc_controller_params MakeControllerParams(const ControllerGains& gains, const VehicleParams& vehicle,
                                               const LoopRates& rates, const CascadeSettings& cascade);

/// FlightController wrapping the C controller. Inputs are rounded to float32
/// as a flight computer's estimator would hand them over; the command is the
/// C controller's u after its own mixing and per-motor clipping.
class CFlightController {
 public:
  /// The C state; the C inner step advances it (it counts its steps since the
  /// last outer step), so InnerStep takes the memory by pointer.
  struct Memory {
    quadsmc_controller_state state{};
    double t_outer_s{0.0};
    bool initialised{false};
  };

  explicit CFlightController(const quadsmc_controller_params& params) : params_(params) {}

  void OuterStep(double t, const RigidBodyState& x, const FlatReference& ref, Memory* mem) const;
  void AttitudeOnlyStep(double t, const AttitudeReference& att, Memory* mem) const;
  /// Checks the C controller's inner-step count against the simulation clock.
  CascadeCommand InnerStep(double t, const RigidBodyState& x, Memory* mem) const;

  const quadsmc_controller_params& params() const { return params_; }

 private:
  const quadsmc_controller_params params_;
};

/// Flies scenario `sc` with the C controller of its gains' kind.
SimulationResult SimulateWithCController(const Scenario& sc, const SimulationOptions& options = {});

/// The C++ reference run of the same scenario (core's Simulate), for comparison.
SimulationResult SimulateWithCppController(const Scenario& sc, const SimulationOptions& options = {});

}  // namespace quadsmc::firmware
