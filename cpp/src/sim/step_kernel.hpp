#pragma once
/// @file
/// Private to the loop (cpp/src/sim): the fast path's step x+ = P x + G u and output row
/// y = C x for N states fixed at compile time, with the state held in AVX2 registers.
///
/// The arithmetic is that of Eigen's fixed-size products in a build without FMA, operation
/// for operation: each entry is summed over the columns in order, multiplies and adds
/// rounded separately, and where Eigen runs its matrix-vector (GEMV) kernel (N >= 8) a zero
/// sum is +0 as there. So a run gives the same
/// bits with or without this kernel (tests/cpp/test_step_kernel.cpp); it is faster because
/// the state never leaves the registers and the vectors are four doubles wide, not two
/// (docs/performance.md). Selected at run time on CPUs with AVX2; builds with FMA (where
/// Eigen fuses multiply-adds) or for other architectures do not compile it.

#include <Eigen/Core>
#include <cstdint>

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(__FMA__)
#define FLEXARM_HAS_AVX2_KERNEL 1
#include <immintrin.h>
#define FLEXARM_AVX2 __attribute__((target("avx2")))
#else
#define FLEXARM_HAS_AVX2_KERNEL 0
#endif

namespace flexarm::detail {

/// True if the AVX2 kernel is compiled in and the CPU runs it.
inline bool avx2_kernel_available() noexcept {
#if FLEXARM_HAS_AVX2_KERNEL
  static const bool available = __builtin_cpu_supports("avx2");
  return available;
#else
  return false;
#endif
}

#if FLEXARM_HAS_AVX2_KERNEL

/// The state x (N doubles, N even, 4 <= N) in registers, and the step and output maps on it.
/// P (N x N), G (N) and C (4 x N) are column-major copies owned by the kernel.
template <int N>
class Avx2StepKernel {
  static_assert(N >= 4 && N % 2 == 0, "the AVX2 kernel needs an even N >= 4");
  static constexpr int kFull = N / 4;          ///< packets of four rows
  static constexpr bool kHalf = (N % 4) != 0;  ///< and one of two
  /// Eigen's choice for Matrix<N, N> * Matrix<N, 1> (GEMV adds +0 at both ends of the sum).
  static constexpr bool kGemv =
      Eigen::internal::product_type<Eigen::Matrix<double, N, N>,
                                    Eigen::Matrix<double, N, 1>>::value == Eigen::GemvProduct;

 public:
  struct State {
    __m256d full[kFull];
    __m128d half;
  };

  /// @param P, C column-major, @param G: copied.
  template <class MatP, class VecG, class MatC>
  Avx2StepKernel(const MatP& P, const VecG& G, const MatC& C) {
    for (int j = 0; j < N; ++j) {
      for (int i = 0; i < N; ++i) P_[j * N + i] = P(i, j);
      for (int i = 0; i < 4; ++i) C_[j * 4 + i] = C(i, j);
      G_[j] = G(j);
    }
  }

  FLEXARM_AVX2 static State load(const double* x) noexcept {
    State s;
    for (int p = 0; p < kFull; ++p) s.full[p] = _mm256_loadu_pd(x + 4 * p);
    s.half = kHalf ? _mm_loadu_pd(x + 4 * kFull) : _mm_setzero_pd();
    return s;
  }

  FLEXARM_AVX2 static void store(const State& s, double* x) noexcept {
    for (int p = 0; p < kFull; ++p) _mm256_storeu_pd(x + 4 * p, s.full[p]);
    if (kHalf) _mm_storeu_pd(x + 4 * kFull, s.half);
  }

  /// x(0).
  FLEXARM_AVX2 static double first(const State& s) noexcept { return _mm256_cvtsd_f64(s.full[0]); }

  /// |x|_inf <= bound, false for a NaN entry (as within() of the loop).
  FLEXARM_AVX2 static bool within(const State& s, double bound) noexcept {
    const __m256d sign = _mm256_set1_pd(-0.0);
    const __m256d b = _mm256_set1_pd(bound);
    int ok = 0xF;
    for (int p = 0; p < kFull; ++p) {
      ok &= _mm256_movemask_pd(_mm256_cmp_pd(_mm256_andnot_pd(sign, s.full[p]), b, _CMP_LE_OQ));
    }
    if (kHalf) {
      const __m128d a = _mm_andnot_pd(_mm256_castpd256_pd128(sign), s.half);
      ok &= _mm_movemask_pd(_mm_cmp_pd(a, _mm256_castpd256_pd128(b), _CMP_LE_OQ)) | 0xC;
    }
    return ok == 0xF;
  }

  /// y = C x, four outputs.
  FLEXARM_AVX2 void outputs(const State& s, double* y) const noexcept {
    __m256d acc = _mm256_mul_pd(_mm256_load_pd(C_), broadcast(s, 0));
    for (int j = 1; j < N; ++j) {
      acc = _mm256_add_pd(acc, _mm256_mul_pd(_mm256_load_pd(C_ + 4 * j), broadcast(s, j)));
    }
    _mm256_storeu_pd(y, acc);
  }

  /// x <- P x + G u. Eigen's GEMV kernel sums from +0 and adds the sum to +0; one addition
  /// of +0 after the sum gives the same bits (the only difference either makes is that a
  /// zero sum is +0, never -0).
  FLEXARM_AVX2 void advance(State& s, double u) const noexcept {
    const __m256d zero = _mm256_setzero_pd();
    __m256d acc[kFull];
    __m128d acc_half = _mm_setzero_pd();
    const __m256d b0 = broadcast(s, 0);
    for (int p = 0; p < kFull; ++p) {
      acc[p] = _mm256_mul_pd(_mm256_load_pd(P_ + 4 * p), b0);
    }
    if (kHalf) {
      acc_half = _mm_mul_pd(_mm_load_pd(P_ + 4 * kFull), _mm256_castpd256_pd128(b0));
    }
    for (int j = 1; j < N; ++j) {
      const __m256d b = broadcast(s, j);
      const double* column = P_ + N * j;
      for (int p = 0; p < kFull; ++p) {
        acc[p] = _mm256_add_pd(acc[p], _mm256_mul_pd(_mm256_loadu_pd(column + 4 * p), b));
      }
      if (kHalf) {
        acc_half = _mm_add_pd(
            acc_half, _mm_mul_pd(_mm_loadu_pd(column + 4 * kFull), _mm256_castpd256_pd128(b)));
      }
    }
    const __m256d uu = _mm256_set1_pd(u);
    for (int p = 0; p < kFull; ++p) {
      if (kGemv) acc[p] = _mm256_add_pd(acc[p], zero);
      s.full[p] = _mm256_add_pd(acc[p], _mm256_mul_pd(_mm256_load_pd(G_ + 4 * p), uu));
    }
    if (kHalf) {
      if (kGemv) acc_half = _mm_add_pd(acc_half, _mm256_castpd256_pd128(zero));
      s.half = _mm_add_pd(acc_half,
                          _mm_mul_pd(_mm_loadu_pd(G_ + 4 * kFull), _mm256_castpd256_pd128(uu)));
    }
  }

 private:
  /// x(j) in every lane, from the registers (j is a constant after unrolling).
  FLEXARM_AVX2 static __m256d broadcast(const State& s, int j) noexcept {
    const int p = j / 4;
    if (p < kFull) {
      switch (j % 4) {
        case 0:
          return _mm256_permute4x64_pd(s.full[p], 0x00);
        case 1:
          return _mm256_permute4x64_pd(s.full[p], 0x55);
        case 2:
          return _mm256_permute4x64_pd(s.full[p], 0xAA);
        default:
          return _mm256_permute4x64_pd(s.full[p], 0xFF);
      }
    }
    return j % 2 == 0 ? _mm256_broadcastsd_pd(s.half)
                      : _mm256_broadcastsd_pd(_mm_unpackhi_pd(s.half, s.half));
  }

  alignas(32) double P_[N * N];
  alignas(32) double G_[N];
  alignas(32) double C_[4 * N];
};

#endif  // FLEXARM_HAS_AVX2_KERNEL

}  // namespace flexarm::detail
