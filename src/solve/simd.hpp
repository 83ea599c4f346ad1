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

namespace medspring {

typedef double Lane4 __attribute__((vector_size(32), aligned(8)));

__attribute__((always_inline)) inline Lane4 load4(const double* p) { return *reinterpret_cast<const Lane4*>(p); }
__attribute__((always_inline)) inline void store4(double* p, Lane4 v) { *reinterpret_cast<Lane4*>(p) = v; }

}  // namespace medspring
