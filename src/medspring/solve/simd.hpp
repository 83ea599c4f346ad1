#pragma once
// Four doubles as one value (a point's x, y, z and an unused lane, or a spring's vector) for
// the solvers' hot loops (internal to the solve module), and the attribute that compiles a
// function twice, for x86-64-v3 (AVX2, FMA) and for any x86-64, picked at load time.
//
// Functions using Lane4 arithmetic should carry MEDSPRING_SIMD_CLONES: in the AVX2 clone a
// Lane4 is one register; in the fallback GCC splits it, slowly but correctly. The clones round
// differently (FMA), so bits are the same run to run on one machine, not across machines.

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define MEDSPRING_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define MEDSPRING_SIMD_CLONES
#endif

#include <cstddef>
#include <new>
#include <vector>

namespace medspring {

/// Allocates on 64-byte boundaries, so no Lane4 of a 4-per-row buffer straddles a cache line
/// (malloc's 16-byte alignment splits every other one, and timings then vary run to run).
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(std::size_t n) {
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64)));
  }
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(64)); }
  friend bool operator==(const CacheLineAllocator&, const CacheLineAllocator&) { return true; }
  friend bool operator!=(const CacheLineAllocator&, const CacheLineAllocator&) { return false; }
};

/// Four doubles per point or per spring.
using Buffer4 = std::vector<double, CacheLineAllocator<double>>;

typedef double Lane4 __attribute__((vector_size(32), aligned(8), may_alias));

// Lane4 values never cross a real call (these are always inlined), so GCC's note that AVX
// vector returns change the ABI does not apply.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
__attribute__((always_inline)) inline Lane4 load4(const double* p) {
  return *reinterpret_cast<const Lane4*>(p);
}
__attribute__((always_inline)) inline void store4(double* p, Lane4 v) {
  *reinterpret_cast<Lane4*>(p) = v;
}
// Lanes I0..I3 of (a, b) as one Lane4 (0-3: a's, 4-7: b's), in GCC's and Clang's spellings.
template <int I0, int I1, int I2, int I3>
__attribute__((always_inline)) inline Lane4 shuffle4(Lane4 a, Lane4 b) {
#if defined(__clang__)
  return __builtin_shufflevector(a, b, I0, I1, I2, I3);
#else
  typedef long Index4 __attribute__((vector_size(32)));
  return __builtin_shuffle(a, b, Index4{I0, I1, I2, I3});
#endif
}
// The Lane4 `bytes` past p: hot loops keep byte offsets (32 per row), which saves a shift per load.
__attribute__((always_inline)) inline Lane4 load4_at(const double* p, int bytes) {
  return *reinterpret_cast<const Lane4*>(reinterpret_cast<const char*>(p) + bytes);
}
#pragma GCC diagnostic pop

// a . b over n values, in four running sums so the additions overlap (a single sum waits on
// each addition in turn; these run every iteration).
inline double dot_product(const double* a, const double* b, size_t n) {
  double s[4] = {0, 0, 0, 0};
  size_t k = 0;
  for (; k + 4 <= n; k += 4)
    for (int l = 0; l < 4; ++l) s[l] += a[k + l] * b[k + l];
  for (; k < n; ++k) s[0] += a[k] * b[k];
  return (s[0] + s[1]) + (s[2] + s[3]);
}

}  // namespace medspring
