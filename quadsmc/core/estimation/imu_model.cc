#include "quadsmc/core/estimation/imu_model.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadsmc::estimation {

namespace {
Vec3d NormalVec(Rng* rng) {
  const double x = rng->Normal();
  const double y = rng->Normal();
  const double z = rng->Normal();
  return Vec3d(x, y, z);
}
}  // namespace

ImuModel::ImuModel(const ImuSpec& spec) : spec_(spec) {
  if (!(spec_.rate_hz > 0.0)) throw std::invalid_argument("ImuSpec.rate_hz must be > 0");
  for (const ImuAxisSpec* a : {&spec_.gyro, &spec_.accel}) {
    if (!(a->full_scale > 0.0) || a->lsb < 0.0 || a->noise_density < 0.0 || a->bias_random_walk < 0.0 ||
        a->initial_bias_sigma < 0.0) {
      throw std::invalid_argument("ImuSpec: full_scale must be > 0 and the other fields >= 0");
    }
  }
}

ImuModelState ImuModel::InitialState(std::uint64_t seed) const {
  ImuModelState s;
  s.rng = Rng(seed);
  s.b_g = spec_.gyro.initial_bias_sigma * NormalVec(&s.rng);
  s.b_a = spec_.accel.initial_bias_sigma * NormalVec(&s.rng);
  return s;
}

ImuModelState ImuModel::InitialState(std::uint64_t seed, const Vec3d& b_g, const Vec3d& b_a) const {
  ImuModelState s;
  s.rng = Rng(seed);
  s.b_g = b_g;
  s.b_a = b_a;
  return s;
}

Vec3d ImuModel::IdealSpecificForce(const TrueKinematics& truth) const {
  return truth.R_WB.transpose() * (truth.a_WB_W + spec_.gravity_mps2 * Vec3d::UnitZ());
}

bool ImuModel::QuantiseAndClip(const ImuAxisSpec& axis, Vec3d* v) {
  bool clipped = false;
  double limit = axis.full_scale;
  if (axis.lsb > 0.0) limit = std::floor(axis.full_scale / axis.lsb) * axis.lsb;
  for (int i = 0; i < 3; ++i) {
    double x = (*v)(i);
    if (axis.lsb > 0.0) x = std::round(x / axis.lsb) * axis.lsb;
    if (x > limit) {
      x = limit;
      clipped = true;
    } else if (x < -limit) {
      x = -limit;
      clipped = true;
    }
    (*v)(i) = x;
  }
  return clipped;
}

ImuSample ImuModel::Sample(const TrueKinematics& truth, double t, ImuModelState* state) const {
  if (state->started) {
    const double dt = std::max(0.0, t - state->t_last_s);
    const double sdt = std::sqrt(dt);
    // eq. (41) integrated exactly over dt: increments of variance sigma_wb^2 dt.
    state->b_g += spec_.gyro.bias_random_walk * sdt * NormalVec(&state->rng);
    state->b_a += spec_.accel.bias_random_walk * sdt * NormalVec(&state->rng);
  }
  state->started = true;
  state->t_last_s = t;

  ImuSample out;
  out.t_s = t;
  out.gyro_B = truth.w_WB_B + state->b_g + GyroSampleSigma() * NormalVec(&state->rng);
  out.accel_B = IdealSpecificForce(truth) + state->b_a + AccelSampleSigma() * NormalVec(&state->rng);
  out.gyro_clipped = QuantiseAndClip(spec_.gyro, &out.gyro_B);
  out.accel_clipped = QuantiseAndClip(spec_.accel, &out.accel_B);
  return out;
}

}  // namespace quadsmc::estimation
