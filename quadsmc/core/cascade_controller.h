// The multi-rate cascade as the flight computer runs it (Section 5 of Xia et al.
// 2017): the position law at the outer rate, the attitude law at the inner rate,
// zero-order hold between them, and the desired angular rates for the inner loop.
// All memory lives in CascadeMemory (with the law's own, if any), owned by the caller.
#pragma once

#include "quadsmc/core/controller_types.h"
#include "quadsmc/core/cpu_dispatch.h"
#include "quadsmc/core/desired_attitude.h"
#include "quadsmc/core/vehicle.h"

namespace quadsmc {

namespace cascade_detail {

/// The held attitude reference moved along its rates by tau [s]:
/// R_WD(t_k) Exp(w_d tau + dw_d tau^2 / 2), w_d + dw_d tau.
[[gnu::always_inline]] inline void Propagate(double tau, AttitudeReference* att) {
  att->R_WD = att->R_WD * ExpSO3<double>(att->w_WD_D * tau + 0.5 * att->dw_WD_D * tau * tau);
  att->w_WD_D += att->dw_WD_D * tau;
}

#if QUADSMC_HAS_AVX2_CLONES
/// Propagate built for AVX2, the same bits (quadsmc/core/cpu_dispatch.h).
QUADSMC_AVX2_CLONE inline void PropagateAvx2(double tau, AttitudeReference* att) { Propagate(tau, att); }
#endif

}  // namespace cascade_detail

/// Where the inner loop's w_d and dw_d come from.
enum class AttitudeRateSource {
  kFeedforward,  ///< differential flatness of the reference (FeedforwardAttitude)
  kNumerical,    ///< filtered finite differences of R_WD at the outer rate (RateDifferentiator)
};

struct CascadeSettings {
  double outer_period_s{0.01};
  AttitudeRateSource rate_source{AttitudeRateSource::kNumerical};
  double rate_filter_time_constant_s{0.005};
  bool propagate_attitude_reference{true};
};

struct CascadeMemory {
  RateDifferentiatorState differentiator;
  AttitudeReference attitude_held;   ///< R_WD, w_d, dw_d from the last outer step
  Vec3d force_W_N{Vec3d::Zero()};    ///< F_d from the last outer step
  Vec3d smc_s_outer_mps{Vec3d::Zero()};  ///< OuterLoopOutput::smc_s_W_mps of the last outer step
  double t_outer_s{0.0};
  bool started{false};
};

/// A law with memory of its own (the integrals of PidController): it names
/// its memory `Law::State`, reads it in ComputeOuter / ComputeInner and
/// advances it with Integrate once per outer period.
template <class Law>
concept LawWithState = requires { typename Law::State; };

/// CascadeMemory plus the memory of a law with state.
template <class LawState>
struct CascadeMemoryWithLaw : CascadeMemory {
  LawState law{};
};

/// The cascade memory for a law: CascadeMemory, plus Law::State for a LawWithState.
template <class Law>
struct CascadeMemoryOf {
  using type = CascadeMemory;
};
template <LawWithState Law>
struct CascadeMemoryOf<Law> {
  using type = CascadeMemoryWithLaw<typename Law::State>;
};

/// What the inner step commands, with the signals the log and metrics need.
struct CascadeCommand {
  Vec4d u{Vec4d::Zero()};  ///< (T [N], M_B [N m])
  Vec3d e_R{Vec3d::Zero()};
  Vec3d e_w{Vec3d::Zero()};
  Vec3d smc_s_inner_radps{Vec3d::Zero()};  ///< InnerLoopOutput::smc_s_B_radps (SMC only, else zero)
  Vec3d smc_s_outer_mps{Vec3d::Zero()};    ///< OuterLoopOutput::smc_s_W_mps (SMC only, else zero)
};

/// Law is SmcController, PdController (ComputeOuter / ComputeInner) or a
/// LawWithState such as PidController, whose memory lives in Memory::law.
template <class Law>
class CascadeController {
 public:
  using Memory = typename CascadeMemoryOf<Law>::type;

  CascadeController(const Law& law, const CascadeSettings& settings)
      : law_(law), settings_(settings), differentiator_(settings.outer_period_s, settings.rate_filter_time_constant_s) {}

  /// Position loop at time t: holds F_d and the attitude reference until the next call.
  void OuterStep(double t, const RigidBodyState& x, const FlatReference& ref, Memory* mem) const {
    // Numerical rates need the feedforward ones only to seed the differentiator.
    const bool numerical = settings_.rate_source == AttitudeRateSource::kNumerical;
    const bool with_rates = !numerical || !mem->started;
    OuterLoopOutput out;
    if constexpr (LawWithState<Law>) {
      out = law_.ComputeOuter(x, ref, mem->law, with_rates);
    } else {
      out = law_.ComputeOuter(x, ref, with_rates);
    }
    mem->force_W_N = out.force_W_N;
    mem->smc_s_outer_mps = out.smc_s_W_mps;
    if (numerical) {
      // Start from the reference's own rates: a start from zero turns the
      // first difference into a dw_d spike (docs/errata.md, "Start-up").
      if (!mem->started) differentiator_.Initialize(out.attitude, &mem->differentiator);
      mem->attitude_held = differentiator_.Update(out.attitude.R_WD, &mem->differentiator);
    } else {
      mem->attitude_held = out.attitude;
    }
    // The integrals advance after the law has used them (forward Euler), the
    // attitude error sampled against the R_WD just held.
    if constexpr (LawWithState<Law>) {
      mem->law = law_.Integrate(x, ref, mem->attitude_held, settings_.outer_period_s, mem->law);
    }
    mem->t_outer_s = t;
    mem->started = true;
  }

  /// Attitude-only experiments (eq. 35): no position loop, no thrust. A law's
  /// integrals hold their values (this step sees no state to integrate).
  void AttitudeOnlyStep(double t, const AttitudeReference& att, Memory* mem) const {
    mem->force_W_N.setZero();
    mem->smc_s_outer_mps.setZero();
    mem->attitude_held = att;
    mem->t_outer_s = t;
    mem->started = true;
  }

  /// Attitude loop at time t, between outer steps. With propagation on, R_WD
  /// moves along the held rates: R_WD(t) = R_WD(t_k) Exp(w_d tau + dw_d tau^2 / 2).
  /// The cascade's inner step only reads `mem`; it takes it by pointer as every FlightController does.
  CascadeCommand InnerStep(double t, const RigidBodyState& x, Memory* mem_ptr) const {
    const Memory& mem = *mem_ptr;
    AttitudeReference att = mem.attitude_held;
    const double tau = t - mem.t_outer_s;
    if (settings_.propagate_attitude_reference && tau > 0.0) {
#if QUADSMC_HAS_AVX2_CLONES
      if (UseAvx2()) {
        cascade_detail::PropagateAvx2(tau, &att);
      } else {
        cascade_detail::Propagate(tau, &att);
      }
#else
      cascade_detail::Propagate(tau, &att);
#endif
    }
    InnerLoopOutput inner;
    if constexpr (LawWithState<Law>) {
      inner = law_.ComputeInner(x, att, mem.law);
    } else {
      inner = law_.ComputeInner(x, att);
    }
    CascadeCommand c;
    c.u << ThrustAlongBodyZ(mem.force_W_N, x.R_WB), inner.moment_B_Nm;
    c.e_R = inner.e_R;
    c.e_w = inner.e_w;
    c.smc_s_inner_radps = inner.smc_s_B_radps;
    c.smc_s_outer_mps = mem.smc_s_outer_mps;
    return c;
  }

  const Law& law() const { return law_; }

 private:
  const Law law_;
  const CascadeSettings settings_;
  const RateDifferentiator differentiator_;
};

}  // namespace quadsmc
