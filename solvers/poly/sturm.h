// Real roots of a polynomial of degree up to 8 by Sturm-sequence bisection.
//
// Coefficients ascending: c[0] + c[1] x + ... + c[degree] x^degree, any scale. Exact zero roots
// are factored out; x is scaled by a power-of-two Fujiwara bound so that the roots lie in
// (-1, 1). The Sturm sequence is built once and stored as its quotients (evaluated in O(n) by the
// three-term recurrence); the roots are isolated by bisection on sign-change counts, then
// polished by safeguarded Laguerre/Newton steps (bisection when a step leaves the bracket) to
// full precision. Repeated roots: a remainder that is rounding noise (told by perturbed chains)
// ends the sequence at gcd(p, p'), and the roots come from the square-free part; a critical
// point of p where p is within rounding of zero is a multiple root. Each distinct real root is
// returned once, sorted ascending; pairs closer than double precision resolves come back as one.
// The degree drop follows the closed forms (see closed_form.h).
// No allocation, no throw; NaN or infinite coefficients, degree outside [0, 8], or a constant
// give 0 roots.
#pragma once

namespace plumb::poly {

constexpr int kMaxSturmDegree = 8;

int SolveSturm(const double* c, int degree, double* roots);

// The same contract for degree up to 6 by the critical points instead of a Sturm chain: the real
// roots of p' (recursively, down to the closed-form quartic) cut the line into intervals where p
// is monotone; one Halley solve per interval whose ends differ in sign (p, p', p'' in one Horner
// pass, stopped on an estimate of the error left). A critical point where p is within rounding of
// zero is a (double) root. Several times cheaper than Sturm when
// the real roots are few and separated (the solvers' eliminants); Sturm remains the reference
// for clusters, where a near-double pair may come back as one root.
constexpr int kMaxCriticalPointDegree = 6;
int SolveByCriticalPoints(const double* c, int degree, double* roots);

// An open interval (lo, hi) of x; lo may be -infinity and hi +infinity.
struct OpenInterval {
  double lo, hi;
};
constexpr int kMaxOpenIntervals = 9;
// SolveByCriticalPoints for only the roots inside some intervals (at most kMaxOpenIntervals,
// ascending and disjoint), for a solver that knows where its roots can be feasible. Descartes'
// rule of signs on each interval (after a Moebius map onto t > 0) drops one without roots and
// gives one with a single root straight to Halley's iteration; only intervals with more (after
// four halvings) or in rounding doubt go to the critical points, solved there alone. The same
// roots to the same precision; no root outside the intervals is refined.
int SolveByCriticalPointsIn(const double* c, int degree, const OpenInterval* intervals, int count,
                            double* roots);

}  // namespace plumb::poly
