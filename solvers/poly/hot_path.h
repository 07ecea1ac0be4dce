// PLUMB_HOT_PATH marks the entry points of the gravity solvers and of their root finders: the work
// of every RANSAC hypothesis.
//
// GCC on x86-64 compiles each marked function twice, with fused multiply-add and for the baseline
// ISA, and the loader picks one for the host (an ifunc). A portable binary thus still gets FMA's
// shorter Horner chains, 10-20% of the two- and three-point solvers (bench_solvers). `flatten`
// inlines the helpers of each copy into it, so that none of them runs baseline code. Elsewhere
// (clang, so the sanitizer build) the macro is empty and the baseline code runs: the Release and
// sanitizer suites between them test both copies.
#pragma once

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define PLUMB_HOT_PATH __attribute__((target_clones("fma", "default"), flatten))
#else
#define PLUMB_HOT_PATH
#endif
