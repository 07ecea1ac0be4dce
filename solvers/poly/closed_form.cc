#include "solvers/poly/closed_form.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "solvers/poly/hot_path.h"
#include "solvers/poly/isolated_root.h"

namespace plumb::poly {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

constexpr double kThird = 1.0 / 3.0;

// Plain comparisons: std::fmax / std::fmin are library calls here (their NaN rules), and the
// inputs are finite by the time they are used.
inline double Max(double a, double b) { return a > b ? a : b; }
inline double Min(double a, double b) { return a < b ? a : b; }

// Degree drop. The coefficients above index j are negligible when all of them are at most
// kDropTolerance times the largest coefficient *and* the roots they carry are isolated, at least
// 2^kGapBits times larger than the others (read off the Newton polygon). The first condition
// alone would drop the leading coefficient of any polynomial whose roots are all large (roots
// near 5000 give a quartic with |c4| / |c0| ~ 1e-15); the second makes the rule about roots that
// are at infinity compared with the rest, the mark of a leading coefficient that is rounding noise.
constexpr double kDropTolerance = 1e-14;

// Roots separated in magnitude by more than 2^kGapBits are solved apart, from the factors of an
// exact splitting (SolveSplit): depressing a polynomial with a huge root turns its small roots
// into a cluster and loses them.
constexpr double kGapBits = 12.0;

// The depression's error on the smallest roots grows with the whole spread of root magnitudes
// (about eps (R / r)^(N - 1), R and r the largest and smallest), not with the widest single gap:
// a quartic with roots 1, 1.001, 2^9 and 2^18 has no 12-bit gap yet loses the close pair to it
// (up to half of such pairs beyond a 12-bit spread). From a spread of kSpreadBits a quartic is
// split at its widest gap once that reaches kMinSplitGapBits, below which the splitting sweeps
// would converge too slowly. Cubics keep their pairs at any spread (the trigonometric form of three
// real roots is stable), so the rule is the quartic's only.
constexpr double kSpreadBits = 8.0;
constexpr double kMinSplitGapBits = 4.0;

// Roots further than 2^kMaxRootBits from 1 in magnitude are solved for t = x / 2^e, 2^e their
// geometric mean: the depressed forms raise the roots' scale to powers up to the sixth (the
// cubic's discriminant h^2 + g^3), which leave the double range for roots beyond about 2^170.
constexpr int kMaxRootBits = 64;

// A Newton step smaller than this (relative) has converged: the next would be of its square.
constexpr double kConvergedStep = 0x1p-30;

// A double root is accepted where the polynomial has a critical point whose value is within
// kDoubleRootUlps * eps * sum_i |c_i x^i|, i.e. where a relative perturbation of the coefficients
// of that size would turn a pair of close complex roots into a real double root.
constexpr double kDoubleRootUlps = 32.0;

// A quadratic factor of the quartic with discriminant in [-kNearDoubleGate * scale^2, 0), scale
// the magnitude of the roots in x, may hide a double root moved into the complex plane by the
// rounding of the depression and factorisation: its critical point is tested as above. Complex
// pairs further from the real axis (about 5e-4 scale) are rejected without an evaluation.
constexpr double kNearDoubleGate = 1e-6;

// Exact power-of-two factor that brings max_abs (> 0, finite) into [1, 2), so that normalising
// the coefficients changes no root.
inline double InversePowerOfTwo(double max_abs) {
  const auto bits = std::bit_cast<std::uint64_t>(max_abs);
  int biased = static_cast<int>((bits >> 52) & 0x7ff);
  if (biased < 1) biased = 1;        // Subnormal: scaled by 2^1022 only; ratios stay exact.
  if (biased > 2045) biased = 2045;  // Keep the factor normal.
  return std::bit_cast<double>(static_cast<std::uint64_t>(2046 - biased) << 52);
}

// log2 |v| rounded down (biased exponent), with zero far below everything.
inline double Log2Magnitude(double v) {
  if (v == 0.0) return -1e6;
  return static_cast<double>((std::bit_cast<std::uint64_t>(v) >> 52) & 0x7ff);
}

constexpr double kInverse[] = {0.0,     1.0,     1.0 / 2, 1.0 / 3, 1.0 / 4,
                               1.0 / 5, 1.0 / 6, 1.0 / 7, 1.0 / 8};

// Where the roots of p (max |p_i| in [1, 2)) fall apart in magnitude, from the Newton polygon of
// the exponents: the roots carried by the coefficients above index j (c_j != 0) are no smaller
// than 2^up with up = min_{l > j} (L_j - L_l) / (l - j), those below no larger than 2^down with
// down = max_{k < j} (L_k - L_j) / (j - k); the gap is up - down (in bits).
struct Shape {
  int degree;       // After dropping negligible top coefficients.
  int split;        // 0, or the index at which the roots separate (see kGapBits and kSpreadBits)...
  double gap_bits;  // ...and by how much.
  int root_exponent = 0;  // No drop, no split: e if all roots are about 2^e, |e| > kMaxRootBits.
};

// The fast front end, true for almost every input: p = c scaled to max |p_i| in [1, 2) (as
// Normalize) where AnalyzeShape would find nothing, by a sufficient test on the exponents L_k of c
// (one read serves the finiteness, the scale and the test): every coefficient normal and finite
// and normal still once scaled, the leading one not negligible (|p_N| >= 2^-45), roots within
// 2^kMaxRootBits of 1, no local concavity 2 L_j - L_{j-1} - L_{j+1} of the exponents reaching
// kGapBits (it bounds the gap at j from above) and, for a quartic, a spread below kSpreadBits
// (AnalyzeShape's slopes times 12, the lcm of 1..4, to stay in integers). False otherwise, with p
// unset: the caller takes the full path.
template <int N>
bool NormalizeBalanced(const double* c, double* p) {
  int L[N + 1];
  int lowest = 0x7ff, highest = 0;
  for (int k = 0; k <= N; ++k) {
    L[k] = static_cast<int>((std::bit_cast<std::uint64_t>(c[k]) >> 52) & 0x7ff);
    lowest = std::min(lowest, L[k]);
    highest = std::max(highest, L[k]);
  }
  // Zero or subnormal; infinite or NaN (or too large to scale by a normal factor); subnormal once
  // scaled.
  bool balanced = lowest != 0 && highest <= 2045 && highest - lowest <= 1022;
  balanced &= highest - L[N] <= 45;                      // 2^-45 > 2 kDropTolerance.
  balanced &= std::abs(L[0] - L[N]) < N * kMaxRootBits;  // |p0 / pN| = prod |roots|.
  for (int j = 1; j < N; ++j) {
    balanced &= 2 * L[j] - L[j - 1] - L[j + 1] < static_cast<int>(kGapBits);
  }
  if constexpr (N == 4) {
    const int largest =
        std::max({12 * (L[3] - L[4]), 6 * (L[2] - L[4]), 4 * (L[1] - L[4]), 3 * (L[0] - L[4])});
    const int smallest =
        std::min({12 * (L[0] - L[1]), 6 * (L[0] - L[2]), 4 * (L[0] - L[3]), 3 * (L[0] - L[4])});
    balanced &= largest - smallest < 12 * static_cast<int>(kSpreadBits);
  }
  if (!balanced) return false;
  const double scale = std::bit_cast<double>(static_cast<std::uint64_t>(2046 - highest) << 52);
  for (int k = 0; k <= N; ++k) p[k] = c[k] * scale;
  return true;
}

template <int N>
Shape AnalyzeShape(const double* p) {
  double log_mag[N + 1];
  for (int k = 0; k <= N; ++k) log_mag[k] = Log2Magnitude(p[k]);
  double gap[N];
  for (int j = 0; j < N; ++j) {
    gap[j] = -1e9;
    if (p[j] == 0.0) continue;
    double up = 1e9, down = -1e9;
    for (int l = j + 1; l <= N; ++l) up = Min(up, (log_mag[j] - log_mag[l]) * kInverse[l - j]);
    for (int k = 0; k < j; ++k) down = Max(down, (log_mag[k] - log_mag[j]) * kInverse[j - k]);
    gap[j] = up - down;
  }
  double max_abs = 0.0;
  for (int k = 0; k <= N; ++k) max_abs = Max(max_abs, std::abs(p[k]));
  double top = 0.0;
  for (int j = N - 1; j >= 0; --j) {
    top = Max(top, std::abs(p[j + 1]));
    if (top > kDropTolerance * max_abs) break;
    // Degree zero only for exact zeros: with no roots below, j = 0 has an infinite gap, and
    // x^3 - r^3 with |r| > 5e4 would lose its root to the first condition alone.
    if (gap[j] >= kGapBits && (j > 0 || top == 0.0)) return {j, 0, 0.0};
  }
  // log2 of the largest and the smallest root magnitude, for the spread.
  double largest = -1e9, smallest = 1e9;
  for (int k = 0; k < N; ++k) largest = Max(largest, (log_mag[k] - log_mag[N]) * kInverse[N - k]);
  for (int l = 1; l <= N; ++l) smallest = Min(smallest, (log_mag[0] - log_mag[l]) * kInverse[l]);
  Shape shape{N, 0, 0.0};
  double widest = N == 4 && largest - smallest >= kSpreadBits ? kMinSplitGapBits : kGapBits;
  for (int j = 1; j < N; ++j) {
    if (gap[j] >= widest) {
      widest = gap[j];
      shape.split = j;
      shape.gap_bits = widest;
    }
  }
  // Unsplit roots of one magnitude, their geometric mean |p0 / pN|^(1/N) (a zero root splits).
  const int mean_exponent = static_cast<int>(log_mag[0] - log_mag[N]) / N;
  if (shape.split == 0 && p[0] != 0.0 && std::abs(mean_exponent) > kMaxRootBits) {
    shape.root_exponent = mean_exponent;
  }
  return shape;
}

template <int N>
bool AllFinite(const double* c) {
  double sum = 0.0;
  for (int i = 0; i <= N; ++i) sum += c[i] * 0.0;  // NaN iff some c[i] is NaN or infinite.
  return sum == 0.0;
}

template <int N>
double MaxAbs(const double* c) {
  double m = 0.0;
  for (int i = 0; i <= N; ++i) m = Max(m, std::abs(c[i]));
  return m;
}

// Copies c scaled by a power of two into p; returns false when c is all zero.
template <int N>
bool Normalize(const double* c, double* p) {
  const double m = MaxAbs<N>(c);
  if (m == 0.0) return false;
  const double s = InversePowerOfTwo(m);
  for (int i = 0; i <= N; ++i) p[i] = c[i] * s;
  return true;
}

// p = c normalised (max |p_i| in [1, 2)) and its shape; false when c is not finite or all zero.
template <int N>
bool Prepare(const double* c, double* p, Shape* shape) {
  if (NormalizeBalanced<N>(c, p)) {
    *shape = {N, 0, 0.0};
    return true;
  }
  if (!AllFinite<N>(c) || !Normalize<N>(c, p)) return false;
  *shape = AnalyzeShape<N>(p);
  return true;
}

// p(x) and p'(x) by Horner.
template <int N>
inline void Eval(const double* p, double x, double* f, double* df) {
  double v = p[N], d = 0.0;
  for (int i = N - 1; i >= 0; --i) {
    d = d * x + v;
    v = v * x + p[i];
  }
  *f = v;
  *df = d;
}

// sum_i |p_i| |x|^i: the scale of the rounding error of evaluating p at x.
template <int N>
inline double EvalAbs(const double* p, double x) {
  const double ax = std::abs(x);
  double v = std::abs(p[N]);
  for (int i = N - 1; i >= 0; --i) v = v * ax + std::abs(p[i]);
  return v;
}

// p(x), p'(x) and the rounding scale sum_i |p_i| |x|^i, in one Horner pass.
template <int N>
inline void EvalWithScale(const double* p, double x, double* f, double* df, double* scale) {
  const double ax = std::abs(x);
  double v = p[N], d = 0.0, a = std::abs(p[N]);
  for (int i = N - 1; i >= 0; --i) {
    d = d * x + v;
    v = v * x + p[i];
    a = a * ax + std::abs(p[i]);
  }
  *f = v;
  *df = d;
  *scale = a;
}

// Up to max_steps Newton steps on p for each root, each kept only if it reduces |p|: the closed
// forms lose digits to cancellation (depression, resolvent) which the original polynomial
// restores. A root where |p| is already within an ulp of its rounding scale is left alone (no
// step can be told from rounding; most closed-form roots are there), and a kept step below
// kConvergedStep (relative) leaves an error of order its square, so the next one is skipped.
template <int N>
void Polish(const double* p, double* x, int n, int max_steps = 2) {
  for (int k = 0; k < n; ++k) {
    double f, df, scale;
    EvalWithScale<N>(p, x[k], &f, &df, &scale);
    if (std::abs(f) <= kEps * scale) continue;
    for (int step = 0; step < max_steps; ++step) {
      if (f == 0.0 || df == 0.0) break;
      const double xn = x[k] - f / df;
      double fn, dfn;
      Eval<N>(p, xn, &fn, &dfn);
      if (!(std::abs(fn) < std::abs(f))) break;
      const bool converged = std::abs(xn - x[k]) <= kConvergedStep * std::abs(xn);
      x[k] = xn;
      f = fn;
      df = dfn;
      if (converged) break;
    }
  }
}

// Moves *x to the nearby critical point of p (Newton on p') and reports whether p vanishes
// there within rounding, i.e. whether *x is a (near-)double real root.
template <int N>
bool RefineDoubleRoot(const double* p, double* x) {
  double dp[N];  // p'
  for (int i = 0; i < N; ++i) dp[i] = (i + 1) * p[i + 1];
  double g, dg;
  Eval<N - 1>(dp, *x, &g, &dg);
  for (int step = 0; step < 2; ++step) {
    if (g == 0.0 || dg == 0.0) break;
    const double xn = *x - g / dg;
    double gn, dgn;
    Eval<N - 1>(dp, xn, &gn, &dgn);
    if (!(std::abs(gn) < std::abs(g))) break;
    *x = xn;
    g = gn;
    dg = dgn;
  }
  double f, df;
  Eval<N>(p, *x, &f, &df);
  return std::abs(f) <= kDoubleRootUlps * kEps * EvalAbs<N>(p, *x);
}

inline void Sort(double* x, int n) {
  for (int i = 1; i < n; ++i) {
    const double v = x[i];
    int j = i - 1;
    for (; j >= 0 && x[j] > v; --j) x[j + 1] = x[j];
    x[j + 1] = v;
  }
}

// Real roots of p[0] + p[1] x + p[2] x^2 (p normalised, p[2] not negligible), ascending.
int QuadraticRoots(const double* p, double* roots) {
  const double a = p[2], b = p[1], c = p[0];
  const double b2 = b * b, ac4 = 4.0 * a * c;
  const double disc = b2 - ac4;
  // The representation error of the coefficients alone moves disc by about eps (b^2 + |4ac|).
  if (std::abs(disc) <= 4.0 * kEps * (b2 + std::abs(ac4))) {
    roots[0] = -0.5 * b / a;
    return 1;
  }
  if (disc < 0.0) return 0;
  // No cancellation: q has the sign of -b and the larger magnitude.
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  const double r1 = q / a, r2 = c / q;
  roots[0] = Min(r1, r2);
  roots[1] = Max(r1, r2);
  return 2;
}

// Cube root without libm's (which goes through frexp and ldexp, about 100 instructions, and is
// off by up to 3.2 ulp). The exponent divided by three in the bits gives a^(-1/3) within 3.5%;
// three division-free Newton steps y <- y (4 - a y^3) / 3 (error -2 e^2 each) reach 3e-10, and
// one Newton step on t^3 = a from t = a y^2 ends within 0.95 ulp (against cbrtl). Zero,
// subnormal and non-finite inputs go to libm.
inline double Cbrt(double x) {
  const double a = std::abs(x);
  if (!(a >= std::numeric_limits<double>::min()) || !(a <= std::numeric_limits<double>::max())) {
    return std::cbrt(x);
  }
  constexpr std::uint64_t kInverseCubeRootBits = 0x553ef00000000000;
  double y = std::bit_cast<double>(kInverseCubeRootBits - std::bit_cast<std::uint64_t>(a) / 3);
  for (int step = 0; step < 3; ++step) y *= (4.0 - a * (y * y * y)) * kThird;
  const double t = a * (y * y);
  return std::copysign(t - (t * t * t - a) / (3.0 * (t * t)), x);
}

// Roots of the depressed cubic t^3 + 3 g t + 2 h, ascending, without polishing. With
// D = h^2 + g^3 > 0 there is one real root (Cardano, cancellation-free form); *pair receives the
// real part -t/2 of the complex pair so that the caller can test it for a double root. Otherwise
// the three real roots come from the trigonometric form.
int DepressedCubic(double g, double h, double* t, double* pair) {
  const double disc = h * h + g * g * g;
  if (disc > 0.0) {
    // u^3 is the root of z^2 + 2 h z - g^3 of larger magnitude; the other cube root is -g / u.
    const double u = Cbrt(-h - std::copysign(std::sqrt(disc), h));
    t[0] = u - g / u;
    *pair = -0.5 * t[0];
    return 1;
  }
  if (g >= 0.0) {  // disc <= 0 with g >= 0 forces g = h = 0: a triple root.
    t[0] = 0.0;
    return 1;
  }
  const double r = std::sqrt(-g);
  const double cos3 = Max(-1.0, Min(1.0, -h / (r * r * r)));
  const double phi = std::acos(cos3) * kThird;  // In [0, pi/3]: the roots come out ordered.
  const double c = r * std::cos(phi), s = std::sqrt(3.0) * r * std::sin(phi);
  t[0] = -c - s;
  t[1] = -c + s;
  t[2] = 2.0 * c;
  return 3;
}

// cos(acos(c) / 3) for c in [-1, 1], as a function of u = cos(acos(c) / 2) = sqrt((1 + c) / 2):
// cos(2/3 acos(u)) is analytic on [0, 1] (the square-root branch points of acos cancel), and a
// degree-8 Chebyshev fit (mpmath) is within 3.8e-9 of it, for a root the Newton step after it
// polishes to rounding. The two libm calls (acos, cos) are several times slower.
inline double CosThirdOfAcos(double u) {
  constexpr double k[9] = {0.5000000037331842,    0.5773496613984112,    -0.11109449276743835,
                           0.053279350849813716,  -0.031925412144979855, 0.01960032093958599,
                           -0.010237508330708245, 0.003654119568944588,  -0.0006260453234631536};
  // Estrin's scheme: shorter dependency chains than Horner.
  const double u2 = u * u, u4 = u2 * u2;
  const double p01 = k[0] + k[1] * u, p23 = k[2] + k[3] * u;
  const double p45 = k[4] + k[5] * u, p67 = k[6] + k[7] * u;
  return (p01 + p23 * u2) + (p45 + p67 * u2) * u4 + k[8] * (u4 * u4);
}

// Largest real root of S^3 + a S^2 + b S + c. Cardano's form is accurate as it is; the
// trigonometric one, through CosThirdOfAcos, takes one Newton step.
double LargestCubicRoot(double a, double b, double c) {
  const double shift = a * kThird;
  const double g = (b - a * shift) * kThird;
  const double h = 0.5 * (c + shift * (2.0 * shift * shift - b));
  const double disc = h * h + g * g * g;
  if (disc > 0.0) {
    const double u = Cbrt(-h - std::copysign(std::sqrt(disc), h));
    return u - g / u - shift;
  }
  if (g >= 0.0) return -shift;
  const double r = std::sqrt(-g);
  const double cos3 = Max(-1.0, Min(1.0, -h / (r * r * r)));
  const double s = 2.0 * r * CosThirdOfAcos(std::sqrt(0.5 + 0.5 * cos3)) - shift;
  // The step is kept only if it is of the size of the approximation error it corrects: larger
  // ones come from a flat resolvent (a double root) where Newton is no better than the start.
  const double f = ((s + a) * s + b) * s + c;
  const double df = (3.0 * s + 2.0 * a) * s + b;
  const double step = f / df;
  return std::abs(step) <= 1e-7 * (std::abs(s) + r) ? s - step : s;
}

// Real roots of y^2 + b y + c (shifted by -shift) appended to x; a near-double root hidden by
// rounding is accepted through RefineDoubleRoot on the quartic p. scale2 is the squared magnitude
// of the quartic's roots in x, against which a discriminant counts as small: the errors of the
// factorisation scale with it, not with the factor's own coefficients (all tiny for a double
// root at the centre of the depressed quartic).
int QuarticFactorRoots(double b, double c, double shift, double scale2, const double* p,
                       double* x) {
  const double b2 = b * b, c4 = 4.0 * c;
  const double disc = b2 - c4;
  if (disc >= 0.0) {
    const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
    if (q == 0.0) {  // b = c = 0.
      x[0] = -shift;
      return 1;
    }
    x[0] = q - shift;
    x[1] = c / q - shift;
    return 2;
  }
  if (disc < -kNearDoubleGate * (b2 + std::abs(c4) + scale2)) return 0;
  x[0] = -0.5 * b - shift;
  return RefineDoubleRoot<4>(p, &x[0]) ? 1 : 0;
}

// Roots of p (degree 0..4, leading coefficient non-zero unless degree 0), by the public solvers.
int SolveDegree(const double* p, int degree, double* roots) {
  switch (degree) {
    case 1:
      roots[0] = -p[0] / p[1];
      return 1;
    case 2:
      return SolveQuadratic(p, roots);
    case 3:
      return SolveCubic(p, roots);
    case 4:
      return SolveQuartic(p, roots);
  }
  return 0;
}

// Roots of p (degree N) that are about 2^e: the roots of q(t) = p(2^e t), which are about 1, times
// 2^e. q_i = p_i 2^(e i) is rescaled to max-norm 1 in the same step, so that none of its
// coefficients leaves the double range; every factor is a power of two.
template <int N>
int SolveScaledRoots(const double* p, int e, double* roots) {
  int top = std::numeric_limits<int>::min();
  for (int i = 0; i <= N; ++i) {
    if (p[i] != 0.0) top = std::max(top, std::ilogb(p[i]) + e * i);
  }
  double q[N + 1];
  for (int i = 0; i <= N; ++i) q[i] = std::ldexp(p[i], e * i - top);
  const int n = SolveDegree(q, N, roots);
  for (int i = 0; i < n; ++i) roots[i] = std::ldexp(roots[i], e);
  return n;
}

// Roots of p with the negligible coefficients above index degree dropped, polished on p itself
// (harmless if the dropped part is noise, exact digits if it is a legitimate huge root).
template <int N>
int SolveDropped(const double* p, int degree, double* roots) {
  const int n = SolveDegree(p, degree, roots);
  Polish<N>(p, roots, n);
  Sort(roots, n);
  return n;
}

// Roots of a factor of p (degree 1..3, ascending coefficients). A double root of p may come out
// of the factor's closed form as a complex pair, the factor's coefficients carrying a few more
// ulps of error than p's: when the factor has fewer real roots than its degree, its critical
// points are tested as double roots of p itself.
template <int N>
int SolveFactor(const double* factor, int degree, const double* p, double* roots) {
  int n = SolveDegree(factor, degree, roots);
  if (degree < 2 || n == degree) return n;
  double critical[2];
  int m = 1;
  if (degree == 2) {
    critical[0] = -0.5 * factor[1] / factor[2];
  } else {
    const double derivative[3] = {factor[1], 2.0 * factor[2], 3.0 * factor[3]};
    m = SolveQuadratic(derivative, critical);
  }
  for (int i = 0; i < m && n < degree; ++i) {
    if (RefineDoubleRoot<N>(p, &critical[i])) roots[n++] = critical[i];
  }
  return n;
}

// Factors p whose roots fall apart in magnitude at index j (gap of at least kGapBits) as A B, A of
// degree j carrying the small roots, B of degree N - j the large ones with B(0) = 1, and returns
// the roots of both. Starting from A = p[0..j], B = p[j..N] / p[j] (each off by about 2^-gap),
// alternate
//   A <- p / B as a power series in x (dividing by a polynomial with large roots from below),
//   B <- p / A by long division from the top (dividing by a polynomial with small roots),
// both stable directions of deflation; each sweep gains about gap bits, so 60 / gap of them (five
// at the 12-bit gap, fifteen at the 4-bit minimum) reach rounding. Each factor is then solved on
// its own, where no huge root spoils the depression.
template <int N>
int SplitBySweeps(const double* p, const Shape& shape, double* roots) {
  const int j = shape.split, m = N - j;
  const int sweeps = static_cast<int>(std::ceil(60.0 / Max(shape.gap_bits, kMinSplitGapBits)));
  double a[N + 1], b[N + 1];
  for (int k = 0; k <= m; ++k) b[k] = p[j + k] / p[j];
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    for (int k = 0; k <= j; ++k) {
      double v = p[k];
      for (int i = 1; i <= k && i <= m; ++i) v -= b[i] * a[k - i];
      a[k] = v;
    }
    double r[N + 1], q[N + 1] = {};  // Zeroed: GCC cannot see that 0 < j < N.
    for (int k = 0; k <= N; ++k) r[k] = p[k];
    const double inverse_lead = 1.0 / a[j];
    for (int k = m; k >= 0; --k) {
      q[k] = r[k + j] * inverse_lead;
      for (int i = 0; i <= j; ++i) r[k + i] -= q[k] * a[i];
    }
    if (q[0] == 0.0 || !std::isfinite(q[0])) break;
    const double inverse_constant = 1.0 / q[0];
    bool changed = false;
    for (int k = 1; k <= m; ++k) {
      const double next = q[k] * inverse_constant;
      changed |= next != b[k];
      b[k] = next;
    }
    if (!changed) break;  // A fixed point: further sweeps repeat it.
  }
  const int n = SolveFactor<N>(a, j, p, roots);
  return n + SolveFactor<N>(b, m, p, roots + n);
}

// The roots of p when a single root stands apart (a split at index 1 or N - 1, about 90% of the
// splits of the solvers' polynomials; the root is real, alone in its magnitude): Newton's iteration
// on it (SmallestRootApart, from a start off by about 2^-gap) converges quadratically where a sweep
// of SplitBySweeps gains gap bits, and the other N - 1 roots come from the deflated factor. -1
// where the iteration fails.
template <int N>
int SplitOffRoot(const double* p, int split, double* roots) {
  const bool largest = split == N - 1;
  double r[N + 1];
  for (int i = 0; i <= N; ++i) r[i] = largest ? p[N - i] : p[i];
  double y, q[N];
  if (!SmallestRootApart(r, N, &y, q)) return -1;
  const double root = largest ? 1.0 / y : y;
  if (!std::isfinite(root)) return -1;
  double factor[N];
  for (int i = 0; i < N; ++i) factor[i] = largest ? q[N - 1 - i] : q[i];
  const int n = SolveFactor<N>(factor, N - 1, p, roots);
  roots[n] = root;
  return n + 1;
}

// Roots of p whose roots fall apart in magnitude (Shape::split), polished on p.
template <int N>
int SolveSplit(const double* p, const Shape& shape, double* roots) {
  int n = -1;
  if (shape.split == 1 || shape.split == N - 1) n = SplitOffRoot<N>(p, shape.split, roots);
  if (n < 0) n = SplitBySweeps<N>(p, shape, roots);
  Polish<N>(p, roots, n);
  Sort(roots, n);
  return n;
}

}  // namespace

int SolveQuadratic(const double c[3], double roots[2]) {
  double p[3];
  Shape shape;
  if (!Prepare<2>(c, p, &shape)) return 0;
  // The stable formula needs no split; only the degree drop applies.
  if (shape.degree < 2) return SolveDropped<2>(p, shape.degree, roots);
  return QuadraticRoots(p, roots);
}

PLUMB_HOT_PATH int SolveCubic(const double c[4], double roots[3]) {
  double p[4];
  Shape shape;
  if (!Prepare<3>(c, p, &shape)) return 0;
  if (shape.degree < 3) return SolveDropped<3>(p, shape.degree, roots);
  if (shape.split > 0) return SolveSplit<3>(p, shape, roots);
  if (shape.root_exponent != 0) return SolveScaledRoots<3>(p, shape.root_exponent, roots);
  // Monic x^3 + a x^2 + b x + d, depressed by x = t - a/3 to t^3 + 3 g t + 2 h.
  const double a = p[2] / p[3], b = p[1] / p[3], d = p[0] / p[3];
  const double shift = a * kThird;
  const double g = (b - a * shift) * kThird;
  const double h = 0.5 * (d + shift * (2.0 * shift * shift - b));
  double t[3], pair = 0.0;
  int n = DepressedCubic(g, h, t, &pair);
  for (int i = 0; i < n; ++i) roots[i] = t[i] - shift;
  if (n == 1 && g < 0.0) {
    // One real root by the discriminant, but the complex pair may be a double root that
    // rounding pushed off the real axis: (x - 1)^2 (x - 2) must not lose x = 1.
    double x = pair - shift;
    if (RefineDoubleRoot<3>(p, &x)) roots[n++] = x;
  }
  Polish<3>(p, roots, n);
  Sort(roots, n);
  return n;
}

PLUMB_HOT_PATH int SolveQuartic(const double c[5], double roots[4]) {
  double p[5];
  Shape shape;
  if (!Prepare<4>(c, p, &shape)) return 0;
  if (shape.degree < 4) return SolveDropped<4>(p, shape.degree, roots);
  if (shape.split > 0) return SolveSplit<4>(p, shape, roots);
  if (shape.root_exponent != 0) return SolveScaledRoots<4>(p, shape.root_exponent, roots);
  // Monic x^4 + a x^3 + b x^2 + cc x + d, depressed by x = y - a/4 to y^4 + P y^2 + Q y + R.
  const double inv = 1.0 / p[4];
  const double a = p[3] * inv, b = p[2] * inv, cc = p[1] * inv, d = p[0] * inv;
  const double s = 0.25 * a, s2 = s * s;
  const double P = b - 6.0 * s2;
  const double Q = cc - 2.0 * s * (b - 4.0 * s2);
  const double R = d - s * (cc - s * (b - 3.0 * s2));

  // Descartes: y^4 + P y^2 + Q y + R = (y^2 + k y + u1)(y^2 - k y + u2) with
  //   u1 + u2 = P + k^2,  k (u2 - u1) = Q,  u1 u2 = R,
  // where S = k^2 is a root of the resolvent S^3 + 2P S^2 + (P^2 - 4R) S - Q^2, which has one
  // in [0, inf): the largest real root is taken, the best separated from S = 0.
  const double S = Max(0.0, LargestCubicRoot(2.0 * P, P * P - 4.0 * R, -Q * Q));
  const double k = std::sqrt(S);
  const double sum = P + S;  // u1 + u2
  // The difference u2 - u1 = diff follows either from the Q equation (diff = Q / k, poor when k
  // is small: the near-biquadratic case) or from the R equation (diff^2 = sum^2 - 4R, poor when
  // the u are close). Each candidate satisfies one equation by construction; keep the one with
  // the smaller residual in the other, weighted by the root scale rho (R ~ rho^4, Q ~ rho^3).
  const double rho = std::sqrt(Max(Max(std::abs(P), S), std::sqrt(std::abs(R))));
  const double diff_r = std::copysign(std::sqrt(Max(0.0, sum * sum - 4.0 * R)), Q);
  double diff = diff_r;
  if (k > 0.0) {
    const double diff_q = Q / k;
    const double residual_q = std::abs(0.25 * (sum * sum - diff_q * diff_q) - R);
    const double residual_r =
        std::abs(0.25 * (sum * sum - diff_r * diff_r) - R) + rho * std::abs(k * diff_r - Q);
    if (residual_q < residual_r) diff = diff_q;
  }
  const double u1 = 0.5 * (sum - diff), u2 = 0.5 * (sum + diff);

  const double scale2 = s2 + rho * rho;
  int n = QuarticFactorRoots(k, u1, s, scale2, p, roots);
  n += QuarticFactorRoots(-k, u2, s, scale2, p, roots + n);
  Polish<4>(p, roots, n);
  Sort(roots, n);
  return n;
}

}  // namespace plumb::poly
