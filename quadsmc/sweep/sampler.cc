#include "quadsmc/sweep/sampler.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "quadsmc/tuning/scenario_set.h"

namespace quadsmc::sweep {

namespace {

// Slots after the quantities' pairs (see SlotOf in sweep_config.cc).
constexpr int kGustSeedSlot = 64;
constexpr int kSensorSeedSlot = 65;

std::uint64_t SeedFrom(double u) {
  // u in [-1, 1) carries 53 random bits: (u + 1) 2^52 is an exact integer in [0, 2^53).
  return static_cast<std::uint64_t>((u + 1.0) * 0x1.0p52) + 1;
}

}  // namespace

double DrawFrom(const Distribution& d, double u0, double u1) {
  if (d.kind == Distribution::Kind::kUniform) return d.min + (d.max - d.min) * 0.5 * (u0 + 1.0);
  // Box-Muller on (0, 1] x [0, 1), truncated at +-4 sigma (the bound the parser checks).
  const double a = 1.0 - 0.5 * (u0 + 1.0);
  const double b = 0.5 * (u1 + 1.0);
  const double z = std::clamp(std::sqrt(-2.0 * std::log(a)) * std::cos(2.0 * M_PI * b), -4.0, 4.0);
  return d.mean + d.sigma * z;
}

SampleDraw DrawSample(const SweepConfig& c, long index) {
  SampleDraw d;
  d.index = index;
  d.base = static_cast<int>(index % static_cast<long>(c.scenarios.size()));
  const int stream = static_cast<int>(index);
  for (const VariedInput& in : c.inputs) {
    const double u0 = tuning::SignedUnit(c.seed, stream, in.slot);
    const double u1 =
        in.deviation.dist.kind == Distribution::Kind::kNormal ? tuning::SignedUnit(c.seed, stream, in.slot + 1) : 0.0;
    d.values.push_back(DrawFrom(in.deviation.dist, u0, u1));
  }
  d.gust_seed = c.random_gust_seed ? SeedFrom(tuning::SignedUnit(c.seed, stream, kGustSeedSlot)) : c.seed;
  d.sensor_seed = c.random_sensor_seed ? SeedFrom(tuning::SignedUnit(c.seed, stream, kSensorSeedSlot)) : 0;
  return d;
}

namespace {

// Disturbances that several `vary` entries build together: one payload step (time and mass), one constant force
// (x, y, z) and one constant torque.
struct JointDisturbances {
  Vec3d force_W_N{Vec3d::Zero()};
  Vec3d torque_B_Nm{Vec3d::Zero()};
  bool has_force{false};
  bool has_torque{false};
  double payload_t_s{0.0};
  double payload_mass_kg{0.0};
  bool has_payload{false};
};

// The vehicle's own quantities (a model step for mass and inertia); false for the other quantities.
bool ApplyVehicleInput(const VariedInput& in, double x, double m0, Scenario* s) {
  const bool pct = in.deviation.percent;
  switch (in.quantity) {
    case Quantity::kMass: {
      // As the tuner's Monte-Carlo samples: the true vehicle differs from
      // t = 0 on, the controller keeps the nominal model.
      ModelStep step;
      step.kind = ModelStep::Kind::kMass;
      step.mass_delta_kg = pct ? x / 100.0 * m0 : x;
      s->disturbances.model_steps.push_back(step);
      return true;
    }
    case Quantity::kInertia: {
      ModelStep step;
      step.kind = ModelStep::Kind::kInertia;
      step.inertia_delta_fraction = x / 100.0;
      s->disturbances.model_steps.push_back(step);
      return true;
    }
    case Quantity::kDrag:
      // pct scales the whole drag (eq. 3's K and the rotor drag D); abs adds to K.
      if (pct) {
        s->vehicle.drag_Ns_per_m *= (1.0 + x / 100.0);
        s->vehicle.rotor_drag_B_Ns_per_m *= (1.0 + x / 100.0);
      } else {
        s->vehicle.drag_Ns_per_m.array() += x;
      }
      return true;
    case Quantity::kMotorMax:
      if (s->vehicle.motor_limits_enabled) {
        s->vehicle.motor_thrust_max_N =
            pct ? s->vehicle.motor_thrust_max_N * (1.0 + x / 100.0) : s->vehicle.motor_thrust_max_N + x;
      }
      return true;
    case Quantity::kMotorTimeConstant: {
      double& tau = s->vehicle.motor_dynamics.time_constant_s;
      tau = pct ? tau * (1.0 + x / 100.0) : tau + x;
      return true;
    }
    case Quantity::kComputationDelay:
      s->vehicle.computation_delay_periods += static_cast<int>(std::floor(x));
      return true;
    default:
      return false;
  }
}

// Disturbances and the start: gusts and the initial position go on the scenario, the joint ones into *joint.
void ApplyDisturbanceInput(const SweepConfig& c, const SampleDraw& d, const VariedInput& in, double x, double m0,
                           Scenario* s, JointDisturbances* joint) {
  const bool pct = in.deviation.percent;
  switch (in.quantity) {
    case Quantity::kPayloadTime:
      joint->payload_t_s = x;
      joint->has_payload = true;
      break;
    case Quantity::kPayloadMass:
      joint->payload_mass_kg = pct ? x / 100.0 * m0 : x;
      joint->has_payload = true;
      break;
    case Quantity::kForceX:
    case Quantity::kForceY:
    case Quantity::kForceZ:
      joint->force_W_N[static_cast<int>(in.quantity) - static_cast<int>(Quantity::kForceX)] = x;
      joint->has_force = true;
      break;
    case Quantity::kTorqueX:
    case Quantity::kTorqueY:
    case Quantity::kTorqueZ:
      joint->torque_B_Nm[static_cast<int>(in.quantity) - static_cast<int>(Quantity::kTorqueX)] = x;
      joint->has_torque = true;
      break;
    case Quantity::kGustSigma: {
      GustSpec g;
      g.sigma_N = Vec3d::Constant(x);
      g.correlation_time_s = c.gust_correlation_time_s;
      g.seed = d.gust_seed;
      s->disturbances.gusts_W.push_back(g);
      break;
    }
    case Quantity::kInitX:
    case Quantity::kInitY:
    case Quantity::kInitZ:
      s->initial_state.p_WB[static_cast<int>(in.quantity) - static_cast<int>(Quantity::kInitX)] += x;
      break;
    default:
      break;
  }
}

// The payload step (when it lands within the run), the force and the torque, after the model steps of the inputs.
void AddJointDisturbances(const JointDisturbances& joint, Scenario* s) {
  if (joint.has_payload && joint.payload_mass_kg != 0.0 && joint.payload_t_s < s->duration_s) {
    ModelStep step;
    step.kind = ModelStep::Kind::kMass;
    step.t_s = joint.payload_t_s;
    step.mass_delta_kg = joint.payload_mass_kg;
    s->disturbances.model_steps.push_back(step);
  }
  if (joint.has_force) {
    TimeProfile f;
    f.amplitude = joint.force_W_N;
    s->disturbances.forces_W.push_back(f);
  }
  if (joint.has_torque) {
    TimeProfile t;
    t.amplitude = joint.torque_B_Nm;
    s->disturbances.torques_B.push_back(t);
  }
}

}  // namespace

Scenario BuildSampleScenario(const SweepConfig& c, const SampleDraw& d) {
  Scenario s = c.scenarios[static_cast<std::size_t>(d.base)];
  s.name = c.scenario_names[static_cast<std::size_t>(d.base)] + "/sample" + std::to_string(d.index);
  if (c.gains) s.gains = *c.gains;
  const double m0 = s.vehicle.mass_kg;
  JointDisturbances joint;
  for (std::size_t k = 0; k < c.inputs.size(); ++k) {
    const VariedInput& in = c.inputs[k];
    const double x = d.values[k];
    if (!ApplyVehicleInput(in, x, m0, &s)) ApplyDisturbanceInput(c, d, in, x, m0, &s, &joint);
  }
  AddJointDisturbances(joint, &s);
  if (c.random_sensor_seed && s.state == StateSource::kEstimated) s.estimation.seed = d.sensor_seed;
  return s;
}

}  // namespace quadsmc::sweep
