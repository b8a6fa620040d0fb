#pragma once
// The Hamiltonian of a control- and disturbance-affine system, its optimal inputs and its
// Lax-Friedrichs dissipation bounds, all derived from the system's drift and Jacobians:
//
//   x' = f(x) + G(x) u + D(x) d,   u in U, d in D
//   H(x, p) = p . f(x) + opt_u (p^T G(x)) . u + opt_d (p^T D(x)) . d
//
// where opt_u is the control's objective (min for reach problems, max for avoid problems) and
// opt_d the disturbance's (the opposite). A system type S provides:
//   static constexpr int kStateDim, kControlDim, kDisturbanceDim;
//   void dynamics(const float* x, float* f, float* G, float* D) const;   // G: N x M, D: N x K, row-major
//   InputSet<M> control_set; InputSet<K> disturbance_set; Objective control_objective;
//
// A system may also supply closed forms for speed (the solver's inner loop), checked against the
// generic forms in the tests:
//   float hamiltonian(const float* x, const float* p) const;
//   void dissipation_bounds(const float* x, float* alpha) const;
#include <cmath>

#include "hjarl/hj/inline.hpp"

#include "hjarl/hj/input_set.hpp"

namespace hjarl::hj {

template <class S>
concept HasClosedFormHamiltonian = requires(const S& s, const float* x, const float* p) {
  { s.hamiltonian(x, p) } -> std::convertible_to<float>;
};
template <class S>
concept HasClosedFormDissipation = requires(const S& s, const float* x, float* a) { s.dissipation_bounds(x, a); };

template <class S>
struct AffineTerms {
  static constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  float f[N];
  float G[N * (M > 0 ? M : 1)];
  float D[N * (K > 0 ? K : 1)];
};

template <class S>
HJARL_INLINE void evaluate_terms(const S& sys, const float* x, AffineTerms<S>& t) {
  sys.dynamics(x, t.f, t.G, t.D);
}

// c = p^T B for an N x J row-major B.
template <int N, int J>
HJARL_INLINE void row_times(const float* p, const float* B, float* c) {
  for (int j = 0; j < J; ++j) c[j] = 0.0f;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < J; ++j) c[j] += p[i] * B[i * J + j];
}

template <class S>
HJARL_INLINE float generic_hamiltonian(const S& sys, const AffineTerms<S>& t, const float* p) {
  constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  float h = 0.0f;
  for (int i = 0; i < N; ++i) h += p[i] * t.f[i];
  if constexpr (M > 0) {
    float c[M];
    row_times<N, M>(p, t.G, c);
    h += sys.control_set.optimum(c, sys.control_objective);
  }
  if constexpr (K > 0) {
    float c[K];
    row_times<N, K>(p, t.D, c);
    h += sys.disturbance_set.optimum(c, opposite(sys.control_objective));
  }
  return h;
}

template <class S>
HJARL_INLINE float generic_hamiltonian(const S& sys, const float* x, const float* p) {
  AffineTerms<S> t;
  evaluate_terms(sys, x, t);
  return generic_hamiltonian(sys, t, p);
}

// H(x, p): the system's closed form when it has one, the generic form otherwise.
template <class S>
HJARL_INLINE float hamiltonian(const S& sys, const float* x, const float* p) {
  if constexpr (HasClosedFormHamiltonian<S>) {
    return sys.hamiltonian(x, p);
  } else {
    return generic_hamiltonian(sys, x, p);
  }
}

// The optimal control at x for a value gradient p (u has kControlDim entries).
template <class S>
HJARL_INLINE void optimal_control(const S& sys, const float* x, const float* p, float* u) {
  constexpr int N = S::kStateDim, M = S::kControlDim;
  if constexpr (M > 0) {
    AffineTerms<S> t;
    evaluate_terms(sys, x, t);
    float c[M];
    row_times<N, M>(p, t.G, c);
    sys.control_set.optimizer(c, sys.control_objective, u);
  }
}

// The worst-case disturbance at x for a value gradient p: it plays against the control.
template <class S>
HJARL_INLINE void optimal_disturbance(const S& sys, const float* x, const float* p, float* d) {
  constexpr int N = S::kStateDim, K = S::kDisturbanceDim;
  if constexpr (K > 0) {
    AffineTerms<S> t;
    evaluate_terms(sys, x, t);
    float c[K];
    row_times<N, K>(p, t.D, c);
    sys.disturbance_set.optimizer(c, opposite(sys.control_objective), d);
  }
}

// alpha_i(x) >= max over u, d of |f_i(x, u, d)| >= |dH/dp_i|: the Lax-Friedrichs dissipation bound.
template <class S>
HJARL_INLINE void generic_dissipation_bounds(const S& sys, const AffineTerms<S>& t, float* alpha) {
  constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  for (int i = 0; i < N; ++i) {
    float centre = t.f[i];
    float spread = 0.0f;
    if constexpr (M > 0) {
      for (int j = 0; j < M; ++j) centre += t.G[i * M + j] * sys.control_set.center[j];
      spread += sys.control_set.spread(&t.G[i * M]);
    }
    if constexpr (K > 0) {
      for (int j = 0; j < K; ++j) centre += t.D[i * K + j] * sys.disturbance_set.center[j];
      spread += sys.disturbance_set.spread(&t.D[i * K]);
    }
    alpha[i] = std::fabs(centre) + spread;
  }
}

template <class S>
HJARL_INLINE void generic_dissipation_bounds(const S& sys, const float* x, float* alpha) {
  AffineTerms<S> t;
  evaluate_terms(sys, x, t);
  generic_dissipation_bounds(sys, t, alpha);
}

template <class S>
HJARL_INLINE void dissipation_bounds(const S& sys, const float* x, float* alpha) {
  if constexpr (HasClosedFormDissipation<S>) {
    sys.dissipation_bounds(x, alpha);
  } else {
    generic_dissipation_bounds(sys, x, alpha);
  }
}

// Full dynamics f(x, u, d).
template <class S>
HJARL_INLINE void dynamics(const S& sys, const float* x, const float* u, const float* d, float* xdot) {
  constexpr int N = S::kStateDim, M = S::kControlDim, K = S::kDisturbanceDim;
  AffineTerms<S> t;
  evaluate_terms(sys, x, t);
  for (int i = 0; i < N; ++i) {
    float v = t.f[i];
    for (int j = 0; j < M; ++j) v += t.G[i * M + j] * u[j];
    for (int j = 0; j < K; ++j) v += t.D[i * K + j] * d[j];
    xdot[i] = v;
  }
}

}  // namespace hjarl::hj
