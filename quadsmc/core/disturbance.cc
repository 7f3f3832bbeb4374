#include "quadsmc/core/disturbance.h"

#include <algorithm>
#include <cmath>

#include "quadsmc/core/estimation/random.h"

namespace quadsmc {

Vec3d TimeProfile::Evaluate(double t) const {
  if (t < t_start_s || t >= t_end_s) return Vec3d::Zero();
  switch (shape) {
    case Shape::kConstant:
      return amplitude;
    case Shape::kSin:
      return amplitude * std::sin(omega_radps * t + phase_rad);
    case Shape::kCos:
      return amplitude * std::cos(omega_radps * t + phase_rad);
  }
  return Vec3d::Zero();
}

GustField::GustField(const GustSpec& spec, double duration_s, double grid_step_s) : spec_(spec), step_s_(grid_step_s) {
  const std::size_t n = static_cast<std::size_t>(std::ceil(std::max(duration_s, 0.0) / step_s_)) + 2;
  samples_.resize(n);
  // Exact discretisation of dx = -x/tau dt + sigma sqrt(2/tau) dW:
  // x_{k+1} = a x_k + sigma sqrt(1 - a^2) n_k, stationary std sigma.
  // The project's portable generator (the standard distributions differ between standard
  // libraries); draws in x, y, z order, each in its own statement, because the order in which
  // function arguments are evaluated is unspecified.
  estimation::Rng rng(spec.seed);
  const auto normal3 = [&rng] {
    Vec3d v;
    for (int i = 0; i < 3; ++i) v[i] = rng.Normal();
    return v;
  };
  const double a = std::exp(-step_s_ / spec.correlation_time_s);
  const double b = std::sqrt(1.0 - a * a);
  Vec3d x = normal3().cwiseProduct(spec.sigma_N);
  for (std::size_t k = 0; k < n; ++k) {
    samples_[k] = x;
    const Vec3d noise = normal3();
    x = a * x + b * spec.sigma_N.cwiseProduct(noise);
  }
}

Vec3d GustField::Evaluate(double t) const {
  if (t < spec_.t_start_s || t >= spec_.t_end_s || t < 0.0) return Vec3d::Zero();
  const double u = t / step_s_;
  const std::size_t i = std::min(static_cast<std::size_t>(u), samples_.size() - 2);
  const double f = std::min(u - static_cast<double>(i), 1.0);
  return (1.0 - f) * samples_[i] + f * samples_[i + 1];
}

Disturbances::Disturbances(const DisturbanceSpec& spec, double duration_s)
    : model_steps_(spec.model_steps), forces_W_(spec.forces_W), torques_B_(spec.torques_B) {
  std::sort(model_steps_.begin(), model_steps_.end(),
            [](const ModelStep& a, const ModelStep& b) { return a.t_s < b.t_s; });
  for (const auto& g : spec.gusts_W) gusts_.emplace_back(g, duration_s);
}

Vec3d Disturbances::ForceW(double t) const {
  Vec3d f = Vec3d::Zero();
  for (const auto& p : forces_W_) f += p.Evaluate(t);
  for (const auto& g : gusts_) f += g.Evaluate(t);
  return f;
}

Vec3d Disturbances::TorqueB(double t) const {
  Vec3d tau = Vec3d::Zero();
  for (const auto& p : torques_B_) tau += p.Evaluate(t);
  return tau;
}

}  // namespace quadsmc
