// Closed-form real roots of polynomials of degree 2, 3 and 4.
//
// Coefficients are in ascending order: c[0] + c[1] x + ... + c[n] x^n; any scale (they are
// normalised by an exact power of two). Roots come back sorted ascending; a repeated root is
// returned at least once (a near-double root, a pair within rounding of the real axis, once).
//  - Quadratic: the cancellation-free formula, accurate as it stands.
//  - Cubic: Cardano or the trigonometric form on the depressed cubic.
//  - Quartic: Descartes' factorisation into two quadratics through the largest root of the
//    resolvent cubic, the factorisation chosen by its residual (near-biquadratic cases).
//  Cubic and quartic roots are polished by Newton steps on the original polynomial; roots far
//  apart in magnitude (a Newton-polygon gap of 2^12) are solved from the factors of an exact
//  splitting, where depressing would lose the small ones. Roots of one magnitude far from 1
//  (beyond 2^64) are solved for x / 2^e, an exact change of variable, so that the powers of the
//  roots the depressed forms build stay in the double range.
// Degree drop: top coefficients are dropped when all are below 1e-14 of the largest and the roots
// they carry are 2^12 times beyond the others (a rounding-noise leading coefficient), so
// polynomials whose roots are merely all large keep their degree.
// No allocation, no throw; NaN or infinite coefficients, or all zero, give 0 roots.
#pragma once

namespace plumb::poly {

int SolveQuadratic(const double c[3], double roots[2]);
int SolveCubic(const double c[4], double roots[3]);
int SolveQuartic(const double c[5], double roots[4]);

}  // namespace plumb::poly
