// SPHARK_CLONES: the hot loops compiled for AVX2 and for the baseline, the version picked when
// the program is loaded.
#pragma once

// SPHARK_CLONES before a function definition: on x86-64, unless the build targets AVX2 already
// (SPHARK_NATIVE), the function is compiled twice, for AVX2 and for the baseline, and the
// loader picks the version the CPU runs (GCC's target_clones, an ifunc): the hot loops get
// 4 lanes where the CPU has them and the binary still runs everywhere. No FMA either way
// (-ffp-contract=off, and the AVX2 target does not enable it): the same bits. The clones are
// made only for a definition the compiler has seen before the function's address is taken or
// it is called: keep the definition above its first use in the file.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__)
#define SPHARK_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SPHARK_CLONES
#endif

// SPHARK_INLINE before a helper the cloned functions call (a template, or an inline function in
// a header): always inlined, so it is compiled into each clone with that clone's target. A
// helper left out of line is one symbol for both clones, compiled for the baseline: the AVX2
// clone would then call 2-lane code for its hottest loop. SPHARK_INLINE_LAMBDA, after a lambda's
// parameter list, does the same for a lambda inside a cloned function.
#if defined(__GNUC__)
#define SPHARK_INLINE __attribute__((always_inline)) inline
#define SPHARK_INLINE_LAMBDA __attribute__((always_inline))
#else
#define SPHARK_INLINE inline
#define SPHARK_INLINE_LAMBDA
#endif
