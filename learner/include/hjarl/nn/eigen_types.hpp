#pragma once
// The matrix conventions of hjarl_nn.
//
// Batches are column-major Eigen matrices with ONE COLUMN PER SAMPLE: an observation batch is
// obs_dim x n, the policy mean act_dim x n, the values 1 x n. A sample is then a contiguous run of
// memory (what a rollout buffer of obs_dim-long records already is), a batch of n samples is the first n
// columns of a preallocated max_batch-column buffer without copying, and W x is one GEMM.
//
// Arguments are Eigen::Ref<const Matrix>: a Matrix, a Map of contiguous memory or a leftCols() block
// binds without a copy. Anything else (a row-major matrix, an expression, a row of a matrix) is
// evaluated into a temporary, which allocates: pass contiguous column-major memory on hot paths.
#include <cstdint>
#include <type_traits>

// GCC 12's AVX-512 intrinsics start from _mm512_undefined_*() values that -Wmaybe-uninitialized flags once
// Eigen's reductions inline them (GCC bug 105593, fixed in GCC 13): silenced for these headers' locations only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Core>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

namespace hjarl::nn {

using Index = Eigen::Index;

template <class S>
using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;
template <class S>
using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// Non-deduced (std::type_identity_t): in a template, S comes from the model, workspace or pointer argument, so a
// Map, a block or a Matrix converts to the Ref; functions without such an argument are plain overloads for
// float and double instead of templates, for the same reason.
template <class S>
using MatrixRef = std::type_identity_t<Eigen::Ref<Matrix<S>>>;
template <class S>
using ConstMatrixRef = std::type_identity_t<Eigen::Ref<const Matrix<S>>>;
template <class S>
using VectorRef = std::type_identity_t<Eigen::Ref<Vector<S>>>;
template <class S>
using ConstVectorRef = std::type_identity_t<Eigen::Ref<const Vector<S>>>;

// Views of the first n columns of a workspace buffer, as contiguous Maps (a Map, unlike a block, binds to
// Ref<const Vector> without a copy even when it is a single row).
template <class S>
using MatrixView = Eigen::Map<Matrix<S>>;
template <class S>
using ConstMatrixView = Eigen::Map<const Matrix<S>>;
template <class S>
using VectorView = Eigen::Map<Vector<S>>;
template <class S>
using ConstVectorView = Eigen::Map<const Vector<S>>;

// Hidden-layer nonlinearity. The values are part of the byte format (serialisation.hpp): never renumber.
enum class Activation : std::uint32_t { tanh = 0, relu = 1 };

const char* to_string(Activation activation);

}  // namespace hjarl::nn
