// A Boost.Odeint algebra and operations for the fixed-size plant state.
//
// odeint's default range_algebra walks any range through iterators and its
// runge_kutta4 (the generic Butcher-tableau stepper) forms every stage with all
// of its coefficients, zeros included: stage 3 is x + 0 dt k1 + dt/2 k2 and
// stage 4 is x + 0 k1 + 0 k2 + dt k3. The two types here keep odeint's stepper
// and its arithmetic, and change how it is carried out:
//  - FixedArrayAlgebra loops over a std::array of known length, so the compiler
//    unrolls and vectorises each stage update;
//  - SkipZeroOperations drops a term whose coefficient is exactly zero. For a
//    finite term, y + 0 * k = y exactly, so the result is bit for bit the one of
//    odeint's default operations; only a non-finite k (a run that has already
//    diverged) can differ. The test is on the coefficient, once per stage: the
//    compiler hoists it out of the element loop.
#pragma once

#include <array>
#include <cstddef>

namespace quadsmc {

/// odeint algebra for std::array states: plain index loops the compiler can vectorise.
struct FixedArrayAlgebra {
  template <class T, std::size_t N, class Op>
  static void for_each3(std::array<T, N>& s1, const std::array<T, N>& s2, const std::array<T, N>& s3, Op op) {
    for (std::size_t i = 0; i < N; ++i) op(s1[i], s2[i], s3[i]);
  }
  template <class T, std::size_t N, class Op>
  static void for_each4(std::array<T, N>& s1, const std::array<T, N>& s2, const std::array<T, N>& s3,
                        const std::array<T, N>& s4, Op op) {
    for (std::size_t i = 0; i < N; ++i) op(s1[i], s2[i], s3[i], s4[i]);
  }
  template <class T, std::size_t N, class Op>
  static void for_each5(std::array<T, N>& s1, const std::array<T, N>& s2, const std::array<T, N>& s3,
                        const std::array<T, N>& s4, const std::array<T, N>& s5, Op op) {
    for (std::size_t i = 0; i < N; ++i) op(s1[i], s2[i], s3[i], s4[i], s5[i]);
  }
  template <class T, std::size_t N, class Op>
  static void for_each6(std::array<T, N>& s1, const std::array<T, N>& s2, const std::array<T, N>& s3,
                        const std::array<T, N>& s4, const std::array<T, N>& s5, const std::array<T, N>& s6, Op op) {
    for (std::size_t i = 0; i < N; ++i) op(s1[i], s2[i], s3[i], s4[i], s5[i], s6[i]);
  }
};

/// odeint operations (the scale_sum family runge_kutta4 uses) that leave out
/// terms with an exactly zero coefficient; see the file comment for why the
/// result is unchanged. Terms are added left to right, as odeint does.
struct SkipZeroOperations {
  template <class F1 = double, class F2 = F1>
  struct scale_sum2 {
    const F1 m_alpha1;
    const F2 m_alpha2;
    scale_sum2(F1 a1, F2 a2) : m_alpha1(a1), m_alpha2(a2) {}
    template <class T>
    void operator()(T& t1, const T& t2, const T& t3) const {
      t1 = m_alpha1 * t2 + m_alpha2 * t3;
    }
    using result_type = void;
  };

  template <class F1 = double, class F2 = F1, class F3 = F2>
  struct scale_sum3 {
    const F1 m_alpha1;
    const F2 m_alpha2;
    const F3 m_alpha3;
    scale_sum3(F1 a1, F2 a2, F3 a3) : m_alpha1(a1), m_alpha2(a2), m_alpha3(a3) {}
    template <class T>
    void operator()(T& t1, const T& t2, const T& t3, const T& t4) const {
      T acc = m_alpha1 * t2;
      if (m_alpha2 != F2(0)) acc = acc + m_alpha2 * t3;
      t1 = acc + m_alpha3 * t4;
    }
    using result_type = void;
  };

  template <class F1 = double, class F2 = F1, class F3 = F2, class F4 = F3>
  struct scale_sum4 {
    const F1 m_alpha1;
    const F2 m_alpha2;
    const F3 m_alpha3;
    const F4 m_alpha4;
    scale_sum4(F1 a1, F2 a2, F3 a3, F4 a4) : m_alpha1(a1), m_alpha2(a2), m_alpha3(a3), m_alpha4(a4) {}
    template <class T>
    void operator()(T& t1, const T& t2, const T& t3, const T& t4, const T& t5) const {
      T acc = m_alpha1 * t2;
      if (m_alpha2 != F2(0)) acc = acc + m_alpha2 * t3;
      if (m_alpha3 != F3(0)) acc = acc + m_alpha3 * t4;
      t1 = acc + m_alpha4 * t5;
    }
    using result_type = void;
  };

  template <class F1 = double, class F2 = F1, class F3 = F2, class F4 = F3, class F5 = F4>
  struct scale_sum5 {
    const F1 m_alpha1;
    const F2 m_alpha2;
    const F3 m_alpha3;
    const F4 m_alpha4;
    const F5 m_alpha5;
    scale_sum5(F1 a1, F2 a2, F3 a3, F4 a4, F5 a5)
        : m_alpha1(a1), m_alpha2(a2), m_alpha3(a3), m_alpha4(a4), m_alpha5(a5) {}
    template <class T>
    void operator()(T& t1, const T& t2, const T& t3, const T& t4, const T& t5, const T& t6) const {
      t1 = m_alpha1 * t2 + m_alpha2 * t3 + m_alpha3 * t4 + m_alpha4 * t5 + m_alpha5 * t6;
    }
    using result_type = void;
  };
};

}  // namespace quadsmc
