#pragma once
// The x86 intrinsics, included once with one warning off for their own
// lines: GCC 12 reports -Wmaybe-uninitialized inside its AVX-512 headers
// wherever they are inlined (the _mm512_undefined_* helpers initialise a
// variable with itself; GCC bug 105593, fixed in GCC 13). Eigen includes
// the same header, so a file that uses Eigen or SIMD includes this first;
// the warning stays on for every line of foamjam's own.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
