#include "solvers/poly/sturm.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "solvers/poly/closed_form.h"
#include "solvers/poly/hot_path.h"
#include "solvers/poly/isolated_root.h"

namespace plumb::poly {
namespace {

constexpr int kMaxN = kMaxSturmDegree;
constexpr double kEps = std::numeric_limits<double>::epsilon();

// Plain comparisons: std::fmax / std::fmin are library calls here (their NaN rules), and the
// inputs are finite by the time they are used.
inline double Max(double a, double b) { return a > b ? a : b; }
inline double Min(double a, double b) { return a < b ? a : b; }

// Degree drop, the rule of the closed forms: the coefficients above index j are dropped when all
// are at most kDropTolerance times the largest coefficient and the roots they carry are isolated,
// at least 2^kGapBits times larger than the others (Newton polygon). Polynomials whose roots are
// merely all large keep their degree.
constexpr double kDropTolerance = 1e-14;
constexpr double kGapBits = 12.0;

// Sturm-count evaluations allowed for isolating the roots of one polynomial. Well-separated
// roots need a few dozen; the budget only bounds pathological clusters (e.g. roots 1e-200 apart).
constexpr int kMaxCountEvaluations = 2000;
constexpr int kMaxRefineIterations = 100;

// Multiple roots (see Verify): a critical point of p with |p| within kMultipleRootUlps * eps of
// its rounding scale is a multiple root; roots of the square-free part with a residual beyond
// kResidualUlps are artefacts. A cluster is narrower than kClusterFraction of the distance to
// the neighbouring roots.
constexpr double kMultipleRootUlps = 2.0;
// SolveByCriticalPoints: a critical point with |p| within kDoubleRootUlps * eps of its rounding
// scale is a double root (the closed forms' rule: rounding moved it into the complex plane).
constexpr double kDoubleRootUlps = 32.0;
constexpr double kResidualUlps = 1024.0;
constexpr double kDerivativeUlps = 64.0;
constexpr double kClusterFraction = 0x1p-10;
constexpr double kPairSearchStart = 0x1p-36;
constexpr int kCriticalPointSteps = 6;
constexpr int kPolishSteps = 4;

// Relative size of the coefficient perturbations that tell noise from signal in the chain (see
// BuildChain), in ulps, and the fraction of the change they cause above which a coefficient is
// noise: a coefficient is noise if a perturbation of kPerturbationUlps * kNoiseFraction ulps
// (linearly) changes it by its own size. Generous on purpose: Verify splits resolvable pairs.
constexpr double kPerturbationUlps = 1024.0;
constexpr double kNoiseFraction = 0.25;
constexpr double kQuiet = 0x1p12;  // See BuildChain.
// A chain element (max-norm 1) whose leading coefficient is below this carries a root far beyond
// the bound, which BuildChain divides out.
constexpr double kFarRootLead = 0x1p-12;

// The Sturm sequence p_0 = p, p_1 = p', p_{i+1} = -rem(p_{i-1}, p_i) / sigma_i (sigma_i > 0
// normalises each element) stored as its quotients:
//   p_{i-1} = q_i p_i - sigma_i p_{i+1}  (i = 1..length-1),  p_{length-1} = q_length p_length.
// p_length is the last non-zero remainder, gcd(p, p'). Dividing the whole sequence by it gives
// values v_i = p_i / p_length with v_length = 1 and v_{length-1} = q_length, from which the
// recurrence recovers every v_i in O(n): the sign changes count the distinct real roots, and
// v_0 = p / gcd(p, p') is the square-free part of p even when p has repeated roots.
// A chain may also end early, at an element p_length without zeros in [-1, 1] (truncated): the
// sign changes still count the roots there, which are then simple, and v_i = p_i from the two
// elements p_length (upper) and p_{length-1} (lower) kept whole, with last = 1 (see BuildChain).
// An element with a root far beyond the bound is kept with that root divided out (deflated).
// (Left uninitialised on purpose: BuildChain writes every entry that is read, and zeroing the
// arrays would cost as much as a count.)
struct SturmChain {
  int length;
  int quotient_degree[kMaxN + 1];
  double quotient[kMaxN + 1][kMaxN + 1];
  double sigma[kMaxN + 1];
  bool square_free;  // gcd(p, p') is a constant p_length = last: then p = last * v_0,
  double last;
  double derivative_scale;  // and p' = last * derivative_scale * v_1.
  bool linear;  // Every quotient below the last is linear (the generic chain), then also:
  double q0[kMaxN + 1], q1[kMaxN + 1];  // quotient[i][0], quotient[i][1], contiguous.
  bool truncated;
  int upper_degree, lower_degree;
  double upper[kMaxN + 1], lower[kMaxN + 1];
  // p_{i+1} = (1 - deflation[i] x) p~_{i+1}: the element kept is p~ (see BuildChain), and the
  // recurrence reads p_{i-1} = q_i p_i - sigma_i (1 - deflation[i] x) p~_{i+1}.
  bool deflated;
  double deflation[kMaxN + 1];
};

// floor(log2 |v|) for normal v (ilogb without the library call); subnormals read as -1023.
inline int Exponent(double v) {
  return static_cast<int>((std::bit_cast<std::uint64_t>(v) >> 52) & 0x7ff) - 1023;
}

// v 2^k, exact unless it under- or overflows (ldexp without the call for the usual range).
inline double TimesPowerOfTwo(double v, int k) {
  if (k < -1022 || k > 1023) return std::ldexp(v, k);
  return v * std::bit_cast<double>(static_cast<std::uint64_t>(k + 1023) << 52);
}

// log2 |v| rounded down (biased exponent), with zero far below everything.
inline double Log2Magnitude(double v) {
  if (v == 0.0) return -1e6;
  return static_cast<double>((std::bit_cast<std::uint64_t>(v) >> 52) & 0x7ff);
}

constexpr double kInverse[] = {0.0,     1.0,     1.0 / 2, 1.0 / 3, 1.0 / 4,
                               1.0 / 5, 1.0 / 6, 1.0 / 7, 1.0 / 8};

// Degree of c once negligible top coefficients are dropped. For j with c_j != 0, the roots
// carried above j are no smaller than 2^up, up = min_{l > j} (L_j - L_l) / (l - j), and those
// below no larger than 2^down, down = max_{k < j} (L_k - L_j) / (j - k) (L = log2 |c|).
int EffectiveDegree(const double* c, int n) {
  double max_abs = 0.0;
  for (int k = 0; k <= n; ++k) max_abs = Max(max_abs, std::abs(c[k]));
  // The usual case, a leading coefficient above the tolerance, needs no magnitudes.
  if (std::abs(c[n]) > kDropTolerance * max_abs) return n;
  double log_mag[kMaxN + 1];
  for (int k = 0; k <= n; ++k) log_mag[k] = Log2Magnitude(c[k]);
  double top = 0.0;
  for (int j = n - 1; j >= 0; --j) {
    top = Max(top, std::abs(c[j + 1]));
    if (top > kDropTolerance * max_abs) break;
    if (c[j] == 0.0) continue;
    double up = 1e9, down = -1e9;
    for (int l = j + 1; l <= n; ++l) up = Min(up, (log_mag[j] - log_mag[l]) * kInverse[l - j]);
    for (int k = 0; k < j; ++k) down = Max(down, (log_mag[k] - log_mag[j]) * kInverse[j - k]);
    // Degree zero only for exact zeros, as in the closed forms: with no roots below, j = 0 has an
    // infinite gap, and x^3 - r^3 with |r| > 5e4 would lose its root to the first condition alone.
    if (up - down >= kGapBits && (j > 0 || top == 0.0)) return j;
  }
  return n;
}

inline double Horner(const double* p, int n, double x) {
  double v = p[n];
  for (int i = n - 1; i >= 0; --i) v = v * x + p[i];
  return v;
}

// A bracket [lo, hi] around a sign change, narrowed to x by the sign f of p(x).
inline void NarrowBracket(double f, bool lo_negative, double x, double* lo, double* hi) {
  if ((f < 0.0) == lo_negative) {
    *lo = x;
  } else {
    *hi = x;
  }
}

template <int N>
inline void HornerWithTwoDerivatives(const double* p, double x, double* f, double* df,
                                     double* ddf) {
  double v = p[N], d = 0.0, dd = 0.0;
  for (int i = N - 1; i >= 0; --i) {
    dd = dd * x + d;
    d = d * x + v;
    v = v * x + p[i];
  }
  *f = v;
  *df = d;
  *ddf = 2.0 * dd;
}

inline void HornerWithTwoDerivatives(const double* p, int n, double x, double* f, double* df,
                                     double* ddf) {
  double v = p[n], d = 0.0, dd = 0.0;
  for (int i = n - 1; i >= 0; --i) {
    dd = dd * x + d;
    d = d * x + v;
    v = v * x + p[i];
  }
  *f = v;
  *df = d;
  *ddf = 2.0 * dd;
}

inline void HornerWithDerivative(const double* p, int n, double x, double* f, double* df) {
  double v = p[n], d = 0.0;
  for (int i = n - 1; i >= 0; --i) {
    d = d * x + v;
    v = v * x + p[i];
  }
  *f = v;
  *df = d;
}

// Builds the chain of p (degree n >= 2, p[n] != 0, max |p_i| in [1, 2), roots in (-1, 1)).
//
// When is a remainder zero? Only local rounding matters for the sign counts (the computed chain
// satisfies its own three-term relations, which is all Sturm's theorem needs), but a repeated
// root of p rarely survives the rounding of p's coefficients exactly: it becomes two real roots
// or a complex pair about sqrt(eps) apart, and the remainder that should vanish is merely tiny.
// So the chains of two perturbed polynomials, c_i (1 + u s_i) with u = kPerturbationUlps * eps
// and signs s_i = 1 or (-1)^i (the first shifts p by u sum |c_i| x^i at x > 0, the second at
// x < 0: a coefficient rounding of the size that splits or merges a double root), are built
// alongside: a coefficient that changes by at least its own size under either perturbation is
// noise, and a remainder of noise is zero. The remainders of close but distinct roots (1e-6
// apart) move by a fraction of a percent.
//
// With kChains = 3 the chain is built with the two perturbed ones. With kChains = 1 only the
// chain itself is, with a running bound on the rounding error of its coefficients (inherited
// from dividend and divisor, plus each division's own, in ulps of the max-norm): while every
// remainder, and its leading coefficient, exceeds kQuiet = 2^12 times its bound, no
// perturbation of kPerturbationUlps * kNoiseFraction = 2^8 ulps could move a coefficient by its
// own size, so there is no noise to find; otherwise (an exact or rounded zero, a degree drop)
// BuildChain<N, 1> returns false and the full test runs. Most chains pass: for well-separated
// roots the bound grows by about ten bits along the chain.
template <int N, int kChains>
bool BuildChain(const double* p, SturmChain* chain) {
  // Coefficient arrays padded with zeros to 2N, so that every inner loop has a fixed trip count
  // (unrolled by the compiler) whatever the degrees met along the chain.
  constexpr int kSize = 2 * N;
  double storage[kChains][2][kSize];
  double* a[kChains];  // Dividends,
  double* b[kChains];  // divisors; swapped, not copied, from one division to the next.
  for (int c = 0; c < kChains; ++c) {
    a[c] = storage[c][0];
    b[c] = storage[c][1];
    for (int i = 0; i < kSize; ++i) a[c][i] = b[c][i] = 0.0;
  }
  chain->truncated = false;
  chain->upper_degree = chain->lower_degree = 0;
  chain->deflated = false;
  int da = N, db = N - 1;
  const double u = kPerturbationUlps * kEps;
  for (int i = 0; i <= N; ++i) {
    a[0][i] = p[i];
    if constexpr (kChains == 3) {
      a[1][i] = p[i] + u * std::abs(p[i]);
      a[2][i] = p[i] + (i % 2 == 0 ? u : -u) * std::abs(p[i]);
    }
  }
  double amplification_a = 1.0, amplification_b = 1.0;  // Relative error of a, b in ulps.
  for (int c = 0; c < kChains; ++c) {
    double max_b = 0.0;
    for (int i = 0; i < N; ++i) {
      b[c][i] = (i + 1) * a[c][i + 1];
      max_b = Max(max_b, std::abs(b[c][i]));
    }
    const double inverse = 1.0 / max_b;
    for (int i = 0; i < N; ++i) b[c][i] *= inverse;
    if (c == 0) chain->derivative_scale = max_b;
  }

  bool linear = true;
  // The chain ends with `length` elements, quotients 1..length-1 read by the recurrence.
  const auto end_chain = [&](int length, bool square_free, double last) {
    chain->length = length;
    chain->square_free = square_free;
    chain->last = last;
    chain->linear = linear;
    for (int i = 1; i < length; ++i) {
      chain->q0[i] = chain->quotient[i][0];
      chain->q1[i] = chain->quotient[i][1];
    }
    return true;
  };
  for (int k = 1;; ++k) {
    double* q = chain->quotient[k];
    const int dq = da - db;
    chain->quotient_degree[k] = dq;
    if (db == 0) {  // Division by a constant leaves no remainder.
      const double inverse = 1.0 / b[0][0];
      for (int j = 0; j <= dq; ++j) q[j] = a[0][j] * inverse;
      return end_chain(k, true, b[0][0]);
    }
    // Long division a = q b + r, r in a[0..db-1]; all chains. b is zero above db, so the inner
    // loop may run to N: beyond db it subtracts nothing, at db it cancels the eliminated term.
    // The generic step (linear quotient) of a single chain is one pass.
    // Its error terms |q0 b_i| + |q1 b_{i-1}| are gathered on the way (see below).
    double terms[N];
    if (kChains == 1 && dq == 1) {
      const double inverse_lead = 1.0 / b[0][db];
      const double q1 = a[0][da] * inverse_lead;
      const double q0 = (a[0][db] - q1 * b[0][db - 1]) * inverse_lead;
      q[1] = q1;
      q[0] = q0;
      double previous = 0.0;  // b[i - 1]
      for (int i = 0; i < N; ++i) {
        const double bi = b[0][i];
        const double t0 = q0 * bi, t1 = q1 * previous;
        a[0][i] -= t0 + t1;
        terms[i] = std::abs(t0) + std::abs(t1);
        previous = bi;
      }
    } else {
      for (int c = 0; c < kChains; ++c) {
        const double inverse_lead = 1.0 / b[c][db];
        for (int j = dq; j >= 0; --j) {
          const double qj = a[c][j + db] * inverse_lead;
          if (c == 0) q[j] = qj;
          double* __restrict target = a[c] + j;
          const double* __restrict divisor = b[c];
          for (int i = 0; i < N; ++i) target[i] -= qj * divisor[i];
        }
      }
    }
    linear &= dq == 1;
    const double* r = a[0];
    int dr = db - 1;
    if constexpr (kChains == 1) {
      // Error bound of r's coefficients in ulps of the max-norm (a and b have max-norm one):
      // inherited from a and from q b, plus the rounding of the terms that made them.
      double q_norm = 0.0;
      for (int j = 0; j <= dq; ++j) q_norm += std::abs(q[j]);
      const double inherited = amplification_a + q_norm * amplification_b;
      if (dq != 1) return false;  // A degree drop: leave it to the full test.
      double error = 0.0, size = 0.0;
      for (int i = 0; i < db; ++i) {
        error = Max(error, terms[i]);
        size = Max(size, std::abs(r[i]));
      }
      error += inherited;
      const double lead_error = inherited + terms[dr];
      // The leading coefficient (the one a noise test looks at) and the whole remainder must be
      // far above their errors; then the next element, r / size, has error error / size.
      const double quiet = kQuiet * kEps;
      if (!(std::abs(r[dr]) > quiet * lead_error) || !(size > quiet * error)) return false;
      amplification_a = amplification_b;
      amplification_b = error / size + 1.0;
    } else {
      auto noise = [&](int i) {
        return std::abs(r[i]) <=
               kNoiseFraction * Max(std::abs(r[i] - a[1][i]), std::abs(r[i] - a[2][i]));
      };
      while (dr >= 0 && noise(dr)) --dr;  // Leading noise is no degree.
      // Zero remainder: b is gcd(p, p') of positive degree.
      if (dr < 0) return end_chain(k, false, 1.0);
    }
    double sigma = 0.0;
    for (int i = 0; i < N; ++i) sigma = Max(sigma, i <= dr ? std::abs(r[i]) : 0.0);
    chain->sigma[k] = sigma;
    // a <- b, b <- -r / sigma (in place in a's storage, zero above dr, then swapped).
    const double scale = -1.0 / sigma;
    for (int c = 0; c < kChains; ++c) {
      for (int i = 0; i < kSize; ++i) a[c][i] = i <= dr ? a[c][i] * scale : 0.0;
      double* t = a[c];
      a[c] = b[c];
      b[c] = t;
    }
    da = db;
    db = dr;
    // A tiny leading coefficient is a root X far beyond the bound. Dividing by b would give a huge
    // quotient, and the chain below it would be ill-conditioned: the next element would share
    // b's root inside the bound to about 1 / X^2. As b = (1 - x / X) b~ with 1 - x / X > 0 on
    // [-1, 1], b~ has b's signs there, and the chain goes on from b~ (a generalised Sturm
    // sequence, whose count is the same); the recurrence multiplies the factor back in.
    chain->deflation[k] = 0.0;
    // 1 / X, the smallest root of b's reversal, with |X| > 4 (so 1 - x / X > 0 on [-1, 1]).
    const auto far_root_inverse = [&](double* inverse) {
      double reversed[N + 1];
      for (int i = 0; i <= db; ++i) reversed[i] = b[0][db - i];
      return SmallestRootApart(reversed, db, inverse, nullptr) && std::abs(*inverse) < 0.25 &&
             *inverse != 0.0;
    };
    double inverse;
    if (db >= 2 && std::abs(b[0][db]) < kFarRootLead && far_root_inverse(&inverse)) {
      if constexpr (kChains == 1) return false;  // Rare: the full test follows the deflation.
      // b~_i = b_i + b~_{i-1} / X from the bottom (the reversal deflated from its top, the stable
      // direction for the largest root), for every chain alike.
      double max_abs = 0.0;
      for (int c = 0; c < kChains; ++c) {
        double previous = 0.0;
        for (int i = 0; i < db; ++i) {
          b[c][i] += previous * inverse;
          previous = b[c][i];
        }
        b[c][db] = 0.0;
        if (c == 0) {
          for (int i = 0; i < db; ++i) max_abs = Max(max_abs, std::abs(b[0][i]));
        }
      }
      --db;
      for (int c = 0; c < kChains; ++c) {
        for (int i = 0; i <= db; ++i) b[c][i] /= max_abs;
      }
      chain->sigma[k] *= max_abs;
      chain->deflation[k] = inverse;
      chain->deflated = true;
    }
    // An element at least twice as far from zero as it can move on [-1, 1] has no zeros there:
    // the chain ends with it. Dividing by it would gain nothing, and where its root lies far
    // beyond the bound (a tiny leading coefficient) the quotient would be huge, and the
    // recurrence would cancel to noise in its terms of that size.
    if (db > 0) {
      double moves = 0.0;
      for (int i = 1; i <= db; ++i) moves += std::abs(b[0][i]);
      if (std::abs(b[0][0]) > 2.0 * moves) {
        chain->truncated = true;
        chain->upper_degree = db;
        chain->lower_degree = da;
        for (int i = 0; i <= db; ++i) chain->upper[i] = b[0][i];
        for (int i = 0; i <= da; ++i) chain->lower[i] = a[0][i];
        return end_chain(k + 1, true, 1.0);
      }
    }
  }
}

// Number of sign changes of v_0..v_length at x (zeros skipped, so that the count is the one just
// right of x and V(lo) - V(hi) counts the distinct roots in (lo, hi]); v_0 goes to *v0 and, if
// asked, v_1 to *v1 (length >= 2).
int SignChanges(const SturmChain& chain, double x, double* v0, double* v1 = nullptr) {
  const int k = chain.length;
  double next = 1.0;  // v_k
  const double* top = chain.quotient[k];
  int top_degree = chain.quotient_degree[k];
  if (chain.truncated) {
    next = Horner(chain.upper, chain.upper_degree, x);
    top = chain.lower;
    top_degree = chain.lower_degree;
  }
  double v = top_degree == 1 ? top[0] + top[1] * x : Horner(top, top_degree, x);
  // An intermediate element that vanishes has neighbours of opposite signs (v_{i-1} = -v_{i+1}),
  // so whichever sign it is given the triple holds one change: only v_0 needs the zero rule.
  bool negative = v < 0.0;
  int changes = negative != (next < 0.0);
  // sigma_i, times the deflated factor (1 - deflation[i] x) where there is one.
  const auto sigma = [&](int i) {
    return chain.deflated ? chain.sigma[i] * (1.0 - chain.deflation[i] * x) : chain.sigma[i];
  };
  if (chain.linear && !chain.deflated) {  // The generic chain: no degree tests in the loop.
    for (int i = k - 1; i >= 2; --i) {
      const double w = (chain.q0[i] + chain.q1[i] * x) * v - chain.sigma[i] * next;
      next = v;
      v = w;
      changes += (w < 0.0) != negative;
      negative = w < 0.0;
    }
  } else {
    for (int i = k - 1; i >= 2; --i) {
      const double w = Horner(chain.quotient[i], chain.quotient_degree[i], x) * v - sigma(i) * next;
      next = v;
      v = w;
      changes += (w < 0.0) != negative;
      negative = w < 0.0;
    }
  }
  if (v1 != nullptr) *v1 = v;
  if (k >= 2) {  // v_0, skipped when zero: the count is then the one just right of x.
    const double q1x = chain.linear ? chain.q0[1] + chain.q1[1] * x
                                    : Horner(chain.quotient[1], chain.quotient_degree[1], x);
    const double w = q1x * v - sigma(1) * next;
    v = w;
    changes += w != 0.0 && (w < 0.0) != negative;
  }
  *v0 = v;
  return changes;
}

// v_0 and its derivative by differentiating the recurrence: the square-free part of p.
void SquareFreePart(const SturmChain& chain, double x, double* f, double* df) {
  const int k = chain.length;
  double next = 1.0, next_d = 0.0;
  double v, d;
  // Only chains with a gcd of positive degree come here: never a truncated one (square-free).
  HornerWithDerivative(chain.quotient[k], chain.quotient_degree[k], x, &v, &d);
  for (int i = k - 1; i >= 1; --i) {
    double qi, dqi;
    HornerWithDerivative(chain.quotient[i], chain.quotient_degree[i], x, &qi, &dqi);
    const double deflation = chain.deflated ? chain.deflation[i] : 0.0;
    const double factor = 1.0 - deflation * x;  // And its derivative -deflation.
    const double w = qi * v - chain.sigma[i] * factor * next;
    const double dw = dqi * v + qi * d - chain.sigma[i] * (factor * next_d - deflation * next);
    next = v;
    next_d = d;
    v = w;
    d = dw;
  }
  *f = v;
  *df = d;
}

// Bisection point of (lo, hi), slightly off the middle: a dyadic midpoint of the power-of-two
// root bound lands exactly on small integer or dyadic roots, where the rounded sign of p says
// nothing about the side.
constexpr double kSplitFraction = 0.5123456789;
inline double Split(double lo, double hi) { return lo + kSplitFraction * (hi - lo); }

// Ceiling of e / k for k > 0.
inline int CeilDiv(int e, int k) { return e >= 0 ? (e + k - 1) / k : -((-e) / k); }

// Exponent E of Fujiwara's bound 2 max(|a_{n-1}/a_n|, |a_{n-2}/a_n|^(1/2), ..., |a_0/(2
// a_n)|^(1/n)) with each k-th root rounded up to a power of two: every root has |x| < 2^E (no pow
// needed).
int RootBoundExponent(const double* p, int n) {
  // With e(v) = floor(log2 v): v_k / lead < 2^(e(v_k) - e(lead) + 1), no division needed.
  const double lead_abs = std::abs(p[n]);
  const int lead = lead_abs >= 0x1p-1022 ? Exponent(lead_abs) : std::ilogb(lead_abs);
  int exponent = std::numeric_limits<int>::min();
  for (int k = 1; k <= n; ++k) {
    const double v = std::abs(p[n - k]);
    if (v == 0.0) continue;
    const int e = Exponent(v) - lead + (k == n ? 0 : 1);  // a_0 / 2: one less.
    const int ek = CeilDiv(e, k);
    if (ek > exponent) exponent = ek;
  }
  if (exponent == std::numeric_limits<int>::min()) exponent = 0;
  return exponent + 1;
}

struct Refiner {
  const double* p;
  int n;
  const SturmChain* chain;
  int* evaluations;
  bool horner;  // Refine on p itself, else on the square-free part v_0 from the chain.

  void Eval(double x, double* f, double* df) const {
    if (horner) {
      HornerWithDerivative(p, n, x, f, df);
    } else {
      SquareFreePart(*chain, x, f, df);
    }
  }

  // Safeguarded root polishing on a bracket with f(lo) f(hi) < 0. On p itself Laguerre's step
  // (cubic convergence, and for real-rooted polynomials convergent from anywhere) is used where
  // it is real, Newton's otherwise; a step leaving the bracket, or not at least halving the step
  // before the last, is replaced by bisection. Start and Iterate are the general form (also on
  // the square-free part); PolishOnP<N> is the same iteration specialised to p of degree N.
  struct Polisher {
    double lo, hi, x, step, last_step;
    bool lo_negative;
    bool polished;   // The last step was Laguerre's or Newton's, not a bisection.
    bool was_cubic;  // It was Laguerre's.
    bool done;
    int iterations;
  };

  // The start: Newton from the end nearer the root (the shorter step) when the derivatives at
  // the ends are known (d_lo, d_hi; zero if not) and it lands inside, else regula falsi.
  void Start(double lo, double hi, double f_lo, double f_hi, double d_lo, double d_hi,
             Polisher* s) const {
    double x = lo - f_lo * (hi - lo) / (f_hi - f_lo);
    const double step_lo = f_lo / d_lo, step_hi = f_hi / d_hi;  // inf or NaN if unknown
    const double from_lo = lo - step_lo, from_hi = hi - step_hi;
    const bool in_lo = from_lo > lo && from_lo<hi, in_hi = from_hi> lo && from_hi < hi;
    if (in_lo && (!in_hi || std::abs(step_lo) < std::abs(step_hi))) {
      x = from_lo;
    } else if (in_hi) {
      x = from_hi;
    }
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
    *s = {lo, hi, x, hi - lo, hi - lo, f_lo < 0.0, false, false, false, 0};
  }

  void Iterate(Polisher* s) const {
    const double x = s->x;
    double f, df, ddf = 0.0;
    if (horner) {
      HornerWithTwoDerivatives(p, n, x, &f, &df, &ddf);
    } else {
      SquareFreePart(*chain, x, &f, &df);
    }
    if (f == 0.0 || ++s->iterations >= kMaxRefineIterations) {
      s->done = true;
      return;
    }
    if ((f < 0.0) == s->lo_negative) {
      s->lo = x;
    } else {
      s->hi = x;
    }
    // Laguerre: x - n f / (f' +- sqrt((n - 1) ((n - 1) f'^2 - n f f''))), sign of f'; Newton
    // where that is not real (or on the square-free part, without f'').
    const double disc = (n - 1) * ((n - 1) * df * df - n * f * ddf);
    const bool cubic = horner && disc >= 0.0;
    double xn = cubic ? x - n * f / (df + std::copysign(std::sqrt(disc), df)) : x - f / df;
    const bool bisect =
        !(xn > s->lo && xn < s->hi) || std::abs(xn - x) > 0.5 * std::abs(s->last_step);
    if (bisect) xn = 0.5 * (s->lo + s->hi);
    s->last_step = s->step;
    s->step = xn - x;
    s->x = xn;
    // Two Laguerre steps in a row tell the convergence constant: with e' ~ K e^3 and steps ~
    // errors, the error left after this one is about |step|^4 / |last_step|^3 (Newton:
    // |step|^3 / |last_step|^2). Below rounding, stop.
    const double a = std::abs(s->step), b = std::abs(s->last_step);
    const double left = cubic && s->was_cubic ? a * a * a * a / (b * b * b) : a * a * a / (b * b);
    s->done = (!bisect && s->polished && left <= kEps * std::abs(xn)) ||
              a <= 2.0 * kEps * std::abs(xn) || xn == x ||
              !(xn > s->lo && xn < s->hi);  // The bracket is down to adjacent doubles.
    s->polished = !bisect;
    s->was_cubic = cubic;
  }

  double Newton(double lo, double hi, double f_lo, double f_hi) const {
    Polisher s;
    Start(lo, hi, f_lo, f_hi, 0.0, 0.0, &s);
    while (!s.done) Iterate(&s);
    return s.x;
  }

  // Bisection on the Sturm count, which alone says which half holds the root; as soon as the
  // chosen half has a strict sign change, Newton takes over.
  double BisectByCount(double lo, double hi, int count_lo, double f_lo, double f_hi) const {
    for (int it = 0; it < kMaxRefineIterations && *evaluations < kMaxCountEvaluations; ++it) {
      const double mid = Split(lo, hi);
      if (!(mid > lo && mid < hi)) break;
      double v0;
      const int count_mid = SignChanges(*chain, mid, &v0);
      ++*evaluations;
      double f_mid, d;
      Eval(mid, &f_mid, &d);
      if (count_lo - count_mid >= 1) {
        hi = mid;
        f_hi = f_mid;
      } else {
        lo = mid;
        count_lo = count_mid;
        f_lo = f_mid;
      }
      if ((f_lo < 0.0 && f_hi > 0.0) || (f_lo > 0.0 && f_hi < 0.0)) {
        return Newton(lo, hi, f_lo, f_hi);
      }
    }
    return 0.5 * (lo + hi);
  }
};

// Whether |p(x)| is within ulps * eps of its rounding scale sum |p_i| |x|^i.
bool WithinRounding(const double* p, int n, double x, double ulps) {
  const double ax = std::abs(x);
  double v = p[n], scale = std::abs(p[n]);
  for (int i = n - 1; i >= 0; --i) {
    v = v * x + p[i];
    scale = scale * ax + std::abs(p[i]);
  }
  return std::abs(v) <= ulps * kEps * scale;
}

// The critical point of p nearest to x, by a few Newton steps on p', each kept only if it
// reduces |p'|.
double CriticalPoint(const double* p, int n, double x) {
  double dp[kMaxN] = {};
  for (int i = 0; i < n; ++i) dp[i] = (i + 1) * p[i + 1];
  double g, dg;
  HornerWithDerivative(dp, n - 1, x, &g, &dg);
  for (int step = 0; step < kCriticalPointSteps; ++step) {
    if (g == 0.0 || dg == 0.0) break;
    const double xn = x - g / dg;
    double gn, dgn;
    HornerWithDerivative(dp, n - 1, xn, &gn, &dgn);
    if (!(std::abs(gn) < std::abs(g))) break;
    x = xn;
    g = gn;
    dg = dgn;
  }
  return x;
}

// Whether |p'(x)| is within kMultipleRootUlps * eps of its rounding scale: at a root of
// multiplicity three or more, where p'' vanishes too and the Newton step on p' is noise.
bool DerivativeWithinRounding(const double* p, int n, double x) {
  const double ax = std::abs(x);
  double v = n * p[n], scale = std::abs(v);
  for (int i = n - 1; i >= 1; --i) {
    v = v * x + i * p[i];
    scale = scale * ax + std::abs(i * p[i]);
  }
  return std::abs(v) <= kDerivativeUlps * kEps * scale;
}

// |p'(x) / p''(x)|: about the distance from x to the nearest critical point of p.
double NewtonStepOnDerivative(const double* p, int n, double x) {
  double dp[kMaxN] = {};
  for (int i = 0; i < n; ++i) dp[i] = (i + 1) * p[i + 1];
  double g, dg;
  HornerWithDerivative(dp, n - 1, x, &g, &dg);
  return std::abs(g / dg);  // inf or NaN (never near) when dg = 0.
}

// Up to kPolishSteps Newton steps on p, each kept only if it reduces |p|.
double Polish(const double* p, int n, double x) {
  double f, df;
  HornerWithDerivative(p, n, x, &f, &df);
  for (int step = 0; step < kPolishSteps; ++step) {
    if (f == 0.0 || df == 0.0) break;
    const double xn = x - f / df;
    double fn, dfn;
    HornerWithDerivative(p, n, xn, &fn, &dfn);
    if (!(std::abs(fn) < std::abs(f))) break;
    x = xn;
    f = fn;
    df = dfn;
  }
  return x;
}

// The roots of a close pair around the critical point x of p (|p(x)| beyond rounding): 2 when p
// changes sign on both sides within max_width (a real pair), else 0 (a complex pair).
int SplitPair(const Refiner& on_p, double x, double max_width, double* out) {
  double fx, d;
  on_p.Eval(x, &fx, &d);
  const bool positive = fx > 0.0;
  double left = 0.0, right = 0.0, f_left = 0.0, f_right = 0.0;
  for (double h = kPairSearchStart * Max(std::abs(x), max_width);
       h <= max_width && (left == 0.0 || right == 0.0); h *= 2.0) {
    double f;
    if (left == 0.0) {
      on_p.Eval(x - h, &f, &d);
      if (f != 0.0 && (f > 0.0) != positive) {
        left = h;
        f_left = f;
      }
    }
    if (right == 0.0) {
      on_p.Eval(x + h, &f, &d);
      if (f != 0.0 && (f > 0.0) != positive) {
        right = h;
        f_right = f;
      }
    }
  }
  if (left == 0.0 || right == 0.0) return 0;
  out[0] = on_p.Newton(x - left, x, f_left, fx);
  out[1] = on_p.Newton(x, x + right, fx, f_right);
  return 2;
}

// Cleans the roots (ascending) of the rounding artefacts of repeated roots, with the test the
// closed forms use: a critical point of p where p is within rounding of zero is a multiple root.
//  - With a non-trivial gcd (the chain merged a cluster), each root r of the square-free part is
//    a cluster if a Newton step on p' from r (the distance to the critical point of p) is much
//    shorter than the distance to the neighbouring roots, or if p' vanishes within rounding at r
//    (multiplicity three or more). At the critical point, p within
//    rounding makes it a multiple root (the critical point its best estimate); beyond, the chain
//    merged a resolvable pair, split here (or dropped if p keeps its sign: a complex pair).
//    Otherwise r is a simple root, polished on p and kept unless p stays far from zero there (an
//    artefact of the square-free part).
//  - Two adjacent roots with a critical point between them where p is within rounding are one.
int Verify(const Refiner& on_p, bool square_free, double* roots, int found) {
  const double* p = on_p.p;
  const int n = on_p.n;
  double out[kMaxN + 2];
  int m = 0;
  for (int i = 0; i < found && m < n; ++i) {
    const double r = roots[i];
    if (square_free) {
      out[m++] = r;
      continue;
    }
    double spacing = 2.0;  // Roots lie in (-1, 1).
    if (i > 0) spacing = Min(spacing, r - roots[i - 1]);
    if (i + 1 < found) spacing = Min(spacing, roots[i + 1] - r);
    const double near = kClusterFraction * spacing;
    if (NewtonStepOnDerivative(p, n, r) <= near || DerivativeWithinRounding(p, n, r)) {
      double x = CriticalPoint(p, n, r);
      if (!(std::abs(x - r) <= near)) x = r;  // Strayed on a flat p' (high multiplicity).
      if (WithinRounding(p, n, x, kMultipleRootUlps)) {
        out[m++] = x;
      } else if (WithinRounding(p, n, r, kMultipleRootUlps)) {
        out[m++] = r;
      } else if (m + 2 <= n) {
        m += SplitPair(on_p, x, near, out + m);
      }
    } else {
      double polished = Polish(p, n, r);
      if (!(std::abs(polished - r) <= near)) polished = r;  // Newton strayed: keep r.
      if (WithinRounding(p, n, polished, kResidualUlps)) out[m++] = polished;
    }
  }
  // Ascending (polishing and splitting may have reordered), then merge clusters.
  for (int i = 1; i < m; ++i) {
    const double v = out[i];
    int j = i - 1;
    for (; j >= 0 && out[j] > v; --j) out[j + 1] = out[j];
    out[j + 1] = v;
  }
  int k = 0;
  for (int i = 0; i < m; ++i) {
    if (k > 0) {
      const double a = roots[k - 1], b = out[i];
      if (b == a) continue;
      if (b - a <= kClusterFraction * (std::abs(a) + std::abs(b))) {
        const double x = CriticalPoint(p, n, 0.5 * (a + b));
        if (x >= a && x <= b && WithinRounding(p, n, x, kMultipleRootUlps)) {
          roots[k - 1] = x;
          continue;
        }
      }
    }
    roots[k++] = out[i];
  }
  return k;
}

// Refiner::Iterate on p, specialised to the degree (unrolled Horner) and with the state in
// registers: the hot loop of the solver.
template <int N>
double PolishOnP(const double* p, const Refiner::Polisher& start) {
  double lo = start.lo, hi = start.hi, x = start.x, step = start.step, last_step = step;
  const bool lo_negative = start.lo_negative;
  bool polished = false, was_cubic = false;
  for (int it = 0; it < kMaxRefineIterations; ++it) {
    double f, df, ddf;
    HornerWithTwoDerivatives<N>(p, x, &f, &df, &ddf);
    if (f == 0.0) return x;
    NarrowBracket(f, lo_negative, x, &lo, &hi);
    // One division and one square root: Laguerre x - n f / (f' +- sqrt(disc)), or Newton
    // x - n f / (n f') where disc < 0.
    const double disc = (N - 1) * ((N - 1) * df * df - N * f * ddf);
    const bool cubic = disc >= 0.0;
    const double denominator = cubic ? df + std::copysign(std::sqrt(disc), df) : N * df;
    double xn = x - N * f / denominator;
    const bool bisect = !(xn > lo && xn < hi) || std::abs(xn - x) > 0.5 * std::abs(last_step);
    if (bisect) xn = 0.5 * (lo + hi);
    last_step = step;
    step = xn - x;
    const double a = std::abs(step), b = std::abs(last_step);
    // The error left, a^4 / b^3 (Laguerre twice) or a^3 / b^2, against eps |xn|, unscaled.
    const double tolerance = kEps * std::abs(xn) * b * b;
    if (!bisect && polished &&
        (cubic && was_cubic ? a * a * a * a <= tolerance * b : a * a * a <= tolerance)) {
      return xn;
    }
    if (a <= 2.0 * kEps * std::abs(xn) || xn == x || !(xn > lo && xn < hi)) return xn;
    polished = !bisect;
    was_cubic = cubic;
    x = xn;
  }
  return x;
}

// Distinct real roots of p (degree n >= 2, p[0] != 0, max |p_i| in [1, 2), all roots inside
// (-1, 1)), ascending.
template <int N>
int SturmRoots(const double* p, double* roots) {
  constexpr int n = N;
  SturmChain chain;
  if (!BuildChain<N, 1>(p, &chain)) BuildChain<N, 3>(p, &chain);
  const double bound = 1.0;
  int evaluations = 2;
  struct Interval {
    double lo, hi;
    int count_lo, count_hi;
    double f_lo, f_hi;  // The refined function at the ends,
    double d_lo, d_hi;  // and its derivative when that is p' (zero otherwise).
  };
  // Intervals waiting on the stack are disjoint and each holds a root, so at most n wait.
  Interval stack[kMaxN + 2];
  int top = 0;
  double v_lo, v_hi, v_mid, w_lo, w_hi, w_mid;  // v_0 and v_1 at the ends and the split point.
  const int count_lo = SignChanges(chain, -bound, &v_lo, &w_lo);
  const int count_hi = SignChanges(chain, bound, &v_hi, &w_hi);
  // p = last v_0 and p' = last derivative_scale v_1 on a square-free chain of length >= 2.
  const double d_scale =
      chain.square_free && chain.length >= 2 ? chain.last * chain.derivative_scale : 0.0;
  stack[top++] = {
      -bound,         bound,         count_lo, count_hi, chain.last * v_lo, chain.last * v_hi,
      d_scale * w_lo, d_scale * w_hi};
  const Refiner refiner{p, n, &chain, &evaluations, chain.square_free};
  Refiner::Polisher polishers[kMaxN];
  int slots[kMaxN];  // Where each polisher's root goes.
  int num_polishers = 0;
  int found = 0;
  while (top > 0 && found < n) {
    const Interval iv = stack[--top];
    const int count = iv.count_lo - iv.count_hi;
    if (count <= 0) continue;
    if (count == 1) {
      if ((iv.f_lo < 0.0 && iv.f_hi > 0.0) || (iv.f_lo > 0.0 && iv.f_hi < 0.0)) {
        refiner.Start(iv.lo, iv.hi, iv.f_lo, iv.f_hi, iv.d_lo, iv.d_hi, &polishers[num_polishers]);
        slots[num_polishers++] = found++;
      } else {
        // No strict sign change: an even-multiplicity root the chain did not resolve, or an
        // end within rounding of a root (f = 0 there says nothing about which interval
        // counted it).
        roots[found++] = refiner.BisectByCount(iv.lo, iv.hi, iv.count_lo, iv.f_lo, iv.f_hi);
      }
      continue;
    }
    const double mid = Split(iv.lo, iv.hi);
    if (!(mid > iv.lo && mid < iv.hi) || evaluations >= kMaxCountEvaluations ||
        top + 2 > kMaxN + 2) {
      roots[found++] = mid;  // An unresolvable cluster: one root for all.
      continue;
    }
    // Rounding near a root can break the monotonicity of the count: clamp it into range.
    int count_mid = SignChanges(chain, mid, &v_mid, &w_mid);
    ++evaluations;
    count_mid = std::min(std::max(count_mid, iv.count_hi), iv.count_lo);
    const double f_mid = chain.last * v_mid, d_mid = d_scale * w_mid;
    // Right first, so the left half is refined first and the roots come out ascending.
    if (count_mid > iv.count_hi) {
      stack[top++] = {mid, iv.hi, count_mid, iv.count_hi, f_mid, iv.f_hi, d_mid, iv.d_hi};
    }
    if (iv.count_lo > count_mid) {
      stack[top++] = {iv.lo, mid, iv.count_lo, count_mid, iv.f_lo, f_mid, iv.d_lo, d_mid};
    }
  }
  for (int k = 0; k < num_polishers; ++k) {
    if (refiner.horner) {
      roots[slots[k]] = PolishOnP<N>(p, polishers[k]);
    } else {
      while (!polishers[k].done) refiner.Iterate(&polishers[k]);
      roots[slots[k]] = polishers[k].x;
    }
  }
  const Refiner on_p{p, n, &chain, &evaluations, true};
  return Verify(on_p, chain.square_free, roots, found);
}

// p, p' and p'' at x with the rounding scale sum |p_i| |x|^i of p there: one Horner pass gives
// all that SolveByCriticalPoints reads at an interval end (sign, double-root test, start).
struct EndPoint {
  double x, f, df, ddf, scale;
};
template <int N>
inline EndPoint Evaluate(const double* p, double x) {
  const double ax = std::abs(x);
  double v = p[N], d = 0.0, dd = 0.0, scale = std::abs(p[N]);
  for (int i = N - 1; i >= 0; --i) {
    dd = dd * x + d;
    d = d * x + v;
    v = v * x + p[i];
    scale = scale * ax + std::abs(p[i]);
  }
  return {x, v, d, 2.0 * dd, scale};
}

// The root of p (degree N) in (lo.x, hi.x), where lo.f, hi.f differ in sign: p monotone there,
// both ends critical points of p or the bound +-1 (CriticalPointRoots), or the only root of the
// interval by Descartes' rule (FewRoots). The start is the second-order Taylor estimate from the
// end with the smaller |p| (at a critical point p' = 0, so the root is about sqrt(-2 p / p'')
// away, where Newton would shoot out), then Halley, a step that leaves the bracket replaced by
// bisection. Halley's step (cubic convergence; p'' comes in the same Horner pass) takes the start,
// typically 1% of the interval off, to full precision in two evaluations: two steps in a row tell
// the convergence constant (e' ~ K e^3, steps ~ errors), the error left after a step a that
// followed a step b is about a^4 / b^3, and the iteration stops once that is below `tolerance`
// relative to x, without evaluating p again, provided |p| fell with the steps (to at most 2 a / b
// of its last value: near a critical point a step is small, Halley's twice the distance to it,
// but |p| is not) and the step's own rounding, eps a, is below it too (a step onto a root far
// smaller than x, a tiny root beside roots of order one, is as long as x). eps gives full
// precision; critical points, which only have to tell the sign of p between roots and find p
// within rounding of zero at a double root, need far less (kCriticalTolerance). Every solve also
// stops where |p| is within one rounding of its terms (sum |p_i| |x|^i): x is then an exact root
// of p with its coefficients moved by at most eps relative, and the sign of p, noise from there
// on, could only bisect the bracket down to adjacent doubles. The caller evaluates p at x between
// steps, so that the evaluations of several roots can run side by side (see CriticalPointRoots).
//
// Far from a cluster of roots (a close pair or a complex pair near the axis, outside the bracket),
// p looks like c (x - z)^m there and Halley closes in only linearly, by (m - 1) / (m + 1) per step
// (at least 1/3). Laguerre's step, exact on c (x - z)^N and cubic near a simple root like
// Halley's, replaces it for the first step, after a bisection, and wherever a Halley step is more
// than kCrawlRatio of the one before.
constexpr double kCrawlRatio = 0.2;
struct MonotoneRoot {
  double lo, hi, x;
  double last = 0.0;    // The last step's length, 0 before the first and after a bisection.
  double last_f = 0.0;  // |p| where it was taken.
  bool lo_negative;

  MonotoneRoot() = default;
  MonotoneRoot(const EndPoint& lo_end, const EndPoint& hi_end)
      : lo(lo_end.x), hi(hi_end.x), lo_negative(lo_end.f < 0.0) {
    const bool from_lo = std::abs(lo_end.f) <= std::abs(hi_end.f);
    const EndPoint& e = from_lo ? lo_end : hi_end;
    // f + df h + ddf h^2 / 2 = 0, the root h nearest the end on the side of the interval:
    // h = -2 f / (df + sigma sqrt(disc)), sigma = -sign f from lo (+ from hi). Towards the root p
    // falls in magnitude, so where df != 0 it has the sign sigma, the cancellation-free choice; at
    // a critical end (df = 0) sigma alone picks the side.
    const double disc = e.df * e.df - 2.0 * e.f * e.ddf;
    if (disc >= 0.0) {
      const double sigma_f = from_lo ? -e.f : e.f;
      x = e.x - 2.0 * e.f / (e.df + std::copysign(std::sqrt(disc), sigma_f));
    } else {
      x = e.x - e.f / e.df;
    }
    if (!(x > lo && x < hi)) x = lo - lo_end.f * (hi - lo) / (hi_end.f - lo_end.f);
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
  }

  // One step from p, p', p'' and the rounding scale at x (Evaluate); true when x is the root.
  template <int N>
  bool Step(const EndPoint& at, double tolerance) {
    const double f = at.f, df = at.df, ddf = at.ddf;
    if (std::abs(f) <= kEps * at.scale) return true;
    NarrowBracket(f, lo_negative, x, &lo, &hi);
    double step = 2.0 * f * df / (2.0 * df * df - f * ddf);
    if (last == 0.0 || std::abs(step) > kCrawlRatio * last) {
      // Laguerre's N / (G + sqrt((N - 1) (N H - G^2))), G = p'/p, H = G^2 - p''/p, with numerator
      // and denominator times p: no division by a small p.
      const double disc = (N - 1) * ((N - 1) * df * df - N * f * ddf);
      step = N * f / (df + std::copysign(std::sqrt(disc > 0.0 ? disc : 0.0), df));
    }
    double xn = x - step;
    const double a = std::abs(step);
    bool done = false;
    if (a <= 4.0 * kEps * std::abs(x)) {
      done = true;  // A step at rounding level may land on a bracket end that x just became.
    } else if (!(xn > lo && xn < hi)) {
      xn = 0.5 * (lo + hi);
      done = !(xn > lo && xn < hi);  // The bracket is down to adjacent doubles.
      last = 0.0;
    } else {
      done = a * a * a * a <= tolerance * std::abs(xn) * last * last * last &&
             std::abs(f) * last <= 2.0 * a * last_f && kEps * a <= tolerance * std::abs(xn);
      last = a;
    }
    x = xn;
    last_f = std::abs(f);
    return done;
  }
};

// Runs the pending solves (degree N, at most N) in rounds, one evaluation per unfinished solve
// each: evaluations of different roots do not wait on each other, so the processor overlaps their
// Horner chains, where one root at a time would wait on each (and on the unpredictable end of its
// iteration) before the next could start. Solve b's root goes to roots[slot[b]].
template <int N>
void SolveInRounds(const double* p, MonotoneRoot* solves, int* slot, int pending, double* roots,
                   double tolerance) {
  for (int it = 0; it < kMaxRefineIterations && pending > 0; ++it) {
    EndPoint at[N];
    for (int b = 0; b < pending; ++b) at[b] = Evaluate<N>(p, solves[b].x);
    int unfinished = 0;
    for (int b = 0; b < pending; ++b) {
      if (solves[b].Step<N>(at[b], tolerance)) {
        roots[slot[b]] = solves[b].x;
      } else {
        solves[unfinished] = solves[b];
        slot[unfinished++] = slot[b];
      }
    }
    pending = unfinished;
  }
  for (int b = 0; b < pending; ++b) roots[slot[b]] = solves[b].x;  // Out of iterations.
}

// Critical points are solved to about 2^-32 (relative): enough to tell the sign of p between
// roots, and to find p within rounding of zero at a double root (p ~ p'' h^2 / 2 there).
constexpr double kCriticalTolerance = 0x1p-32;

// Distinct real roots of p (degree N >= 5, p[N] != 0, all roots inside (-1, 1)) inside the given
// intervals (ascending, disjoint, within [-1, 1]), ascending, by its critical points: the real
// roots of p' inside them (the same way, down to the closed-form quartic) cut each interval into
// pieces on which p is monotone, so a piece whose ends differ in sign holds exactly one root; one
// without a sign change holds none. A critical point where p is within rounding of zero is a
// multiple root. No chain and no counts: one closed-form quartic and a Halley solve per sign
// change. `tolerance` as in MonotoneRoot.
//
// The interval ends are evaluated in one loop, and the Halley solves advance in rounds
// (SolveInRounds).
template <int N>
int CriticalPointRoots(const double* p, const OpenInterval* intervals, int count, double* roots,
                       double tolerance = kEps) {
  double dp[N];
  for (int i = 0; i < N; ++i) dp[i] = (i + 1) * p[i + 1];
  double critical[N];
  int m;
  if constexpr (N == 5) {
    m = SolveQuartic(dp, critical);
  } else {
    m = CriticalPointRoots<N - 1>(dp, intervals, count, critical, kCriticalTolerance);
  }
  // The ends: those of each interval with the critical points inside it between them, ascending
  // without repeats. The first end of an interval closes no piece.
  constexpr int kMaxEnds = N - 1 + 2 * kMaxOpenIntervals;
  double ends_x[kMaxEnds];
  bool is_critical[kMaxEnds], opens[kMaxEnds];
  int ends = 0;
  for (int i = 0, c = 0; i < count; ++i) {
    ends_x[ends] = intervals[i].lo;
    is_critical[ends] = false;
    opens[ends++] = true;
    for (; c < m && critical[c] < intervals[i].hi; ++c) {
      if (critical[c] > ends_x[ends - 1]) {
        ends_x[ends] = critical[c];
        is_critical[ends] = true;
        opens[ends++] = false;
      }
    }
    ends_x[ends] = intervals[i].hi;
    is_critical[ends] = false;
    opens[ends++] = false;
  }
  EndPoint end[kMaxEnds];
  for (int k = 0; k < ends; ++k) end[k] = Evaluate<N>(p, ends_x[k]);

  MonotoneRoot solves[N];
  int slot[N];  // Where each solve's root goes in roots.
  int pending = 0, found = 0;
  for (int k = 1; k < ends; ++k) {
    if (opens[k]) continue;
    const EndPoint& previous = end[k - 1];
    EndPoint& here = end[k];
    if (is_critical[k] && std::abs(here.f) <= kDoubleRootUlps * kEps * here.scale) {
      roots[found++] = here.x;
      here.f = 0.0;  // Neither neighbouring interval counts it again.
    } else if ((previous.f < 0.0 && here.f > 0.0) || (previous.f > 0.0 && here.f < 0.0)) {
      solves[pending] = MonotoneRoot(previous, here);
      slot[pending++] = found++;
    }
  }
  SolveInRounds<N>(p, solves, slot, pending, roots, tolerance);
  return found;
}

// Descartes' rule of signs in the Bernstein basis. The coefficients b_k of p on (lo, hi), p(x) =
// sum_k b_k C(N, k) u^k (1 - u)^(N - k) with u = (x - lo) / (hi - lo), are those of (1 + t)^N
// p((lo + hi t) / (1 + t)), whose roots t > 0 are those of p in (lo, hi), divided by C(N, k): their
// sign variations exceed the number of roots there by an even count, so 0 variations mean no root
// and 1 exactly one. b_0 = p(lo) and b_N = p(hi), and de Casteljau's steps split them into the
// coefficients of two parts of the interval without going back to p. Each coefficient travels
// beside a bound on the magnitude of its terms, in one two-lane vector (GCC and clang), one
// operation for both.
using Pair = double __attribute__((vector_size(16)));
template <int N>
struct Piece {
  double lo, hi;
  int splits;  // Subdivisions since the coefficients were computed from p.
  Pair b[N + 1];
};

// The substitution: p(x + lo), x scaled by hi - lo, reversed, shifted by 1, each coefficient then
// divided by its binomial; the same steps on |p| and |lo| bound each coefficient's terms. Each
// passes through at most 3 N + 3 roundings.
template <int N>
void ToBernstein(const double* p, double lo, double hi, Piece<N>* piece) {
  static constexpr auto kInverseBinomial = [] {
    std::array<double, N + 1> inverse{};
    double binomial = 1.0;
    for (int k = 0; k <= N; ++k) {
      inverse[k] = 1.0 / binomial;
      binomial = binomial * (N - k) / (k + 1);
    }
    return inverse;
  }();
  piece->lo = lo;
  piece->hi = hi;
  piece->splits = 0;
  const Pair shift = {lo, std::abs(lo)};
  const double width = hi - lo;
  Pair a[N + 1];
  for (int i = 0; i <= N; ++i) a[i] = Pair{p[i], std::abs(p[i])};
  for (int i = 0; i < N; ++i) {
    for (int j = N - 1; j >= i; --j) a[j] += shift * a[j + 1];
  }
  Pair r[N + 1];
  double power = 1.0;
  for (int k = 0; k <= N; ++k) {
    r[N - k] = a[k] * power;
    power *= width;
  }
  for (int i = 0; i < N; ++i) {
    for (int j = N - 1; j >= i; --j) r[j] += r[j + 1];
  }
  for (int k = 0; k <= N; ++k) piece->b[k] = r[N - k] * kInverseBinomial[k];  // r_j = C b_(N-j).
}

// The number of roots of p in the piece when Descartes' rule tells it (0 or 1), more, or -1 when
// rounding leaves a coefficient's sign in doubt. Each subdivision adds at most 3 N roundings;
// the allowance is twice the count.
constexpr double kDescartesUlps = 64.0;
template <int N>
int DescartesBound(const Piece<N>& piece) {
  const double tolerance = (kDescartesUlps + 6.0 * N * piece.splits) * kEps;
  bool certain = true;
  unsigned negative = 0;
  for (int k = 0; k <= N; ++k) {
    certain = certain & (std::abs(piece.b[k][0]) > tolerance * piece.b[k][1]);
    negative |= static_cast<unsigned>(piece.b[k][0] < 0.0) << k;
  }
  return certain ? std::popcount((negative ^ (negative >> 1)) & ((1u << N) - 1)) : -1;
}

// De Casteljau at middle = Split(lo, hi): the coefficients of (lo, middle) and (middle, hi), exact
// but for the rounding of middle (a root that close to it would leave b_0 or b_N in doubt).
// Convex combinations, so the bounds stay bounds. `left` or `right` may be `whole`.
template <int N>
void Subdivide(const Piece<N>& whole, Piece<N>* left, Piece<N>* right) {
  const double middle = Split(whole.lo, whole.hi);
  Piece<N> l{whole.lo, middle, whole.splits + 1, {}};
  Piece<N> r{middle, whole.hi, whole.splits + 1, {}};
  Pair level[N + 1];
  for (int k = 0; k <= N; ++k) level[k] = whole.b[k];
  l.b[0] = level[0];
  r.b[N] = level[N];
  for (int j = 1; j <= N; ++j) {
    for (int k = 0; k <= N - j; ++k) level[k] += kSplitFraction * (level[k + 1] - level[k]);
    l.b[j] = level[0];
    r.b[N - j] = level[N - j];
  }
  *left = l;
  *right = r;
}

// p, p' and p'' at the piece's ends from its coefficients, all a solve's start reads (no rounding
// scale: the solve's own evaluations supply it).
template <int N>
void EndsOf(const Piece<N>& piece, EndPoint* lo, EndPoint* hi) {
  const double inverse_width = 1.0 / (piece.hi - piece.lo);
  const double d1 = N * inverse_width, d2 = (N - 1) * d1 * inverse_width;
  const double b0 = piece.b[0][0], b1 = piece.b[1][0], b2 = piece.b[2][0];
  const double c0 = piece.b[N][0], c1 = piece.b[N - 1][0], c2 = piece.b[N - 2][0];
  *lo = {piece.lo, b0, d1 * (b1 - b0), d2 * (b2 - 2.0 * b1 + b0), 0.0};
  *hi = {piece.hi, c0, d1 * (c0 - c1), d2 * (c0 - 2.0 * c1 + c2), 0.0};
}

// Splits of one interval before its roots are left to CriticalPointRoots.
constexpr int kMaxDescartesSplits = 4;

// CriticalPointRoots<N> for intervals that are expected to hold few roots (a solver's feasible
// ones): an interval where Descartes' rule finds no root is dropped and one where it finds exactly
// one (p differs in sign at its ends) gets a Halley solve; one with more, or in doubt, is split
// (at most kMaxDescartesSplits times) and then left to CriticalPointRoots with the others like it.
// Most calls thus need no critical points, and so neither their quartic. p need not be monotone on
// an interval with one root, where a small step may come from a point near a critical point rather
// than near the root: MonotoneRoot's stop on the estimate of the error left also asks |p| to have
// fallen with the step there.
template <int N>
int FewRoots(const double* p, const OpenInterval* intervals, int count, double* roots) {
  Piece<N> stack[kMaxOpenIntervals + kMaxDescartesSplits + 1];
  int top = 0;
  for (int i = count - 1; i >= 0; --i)
    ToBernstein<N>(p, intervals[i].lo, intervals[i].hi, &stack[top++]);
  OpenInterval hard[kMaxOpenIntervals];  // Ascending: pieces leave the stack left to right.
  int hard_count = 0;
  MonotoneRoot solves[N];
  int slot[N];
  int pending = 0;
  while (top > 0) {
    Piece<N>& piece = stack[--top];
    const int v = DescartesBound<N>(piece);
    if (v == 0) continue;
    if (v == 1) {
      if (pending == N) return CriticalPointRoots<N>(p, intervals, count, roots);
      EndPoint lo, hi;
      EndsOf<N>(piece, &lo, &hi);
      solves[pending] = MonotoneRoot(lo, hi);
      slot[pending] = pending;
      ++pending;
    } else if (piece.splits < kMaxDescartesSplits) {
      Subdivide<N>(piece, &stack[top + 1], &stack[top]);  // piece is stack[top]: right goes there.
      top += 2;
    } else if (hard_count < kMaxOpenIntervals) {
      hard[hard_count++] = {piece.lo, piece.hi};
    } else {
      return CriticalPointRoots<N>(p, intervals, count, roots);
    }
  }
  const int found = pending;
  SolveInRounds<N>(p, solves, slot, pending, roots, kEps);
  if (hard_count == 0) return found;
  // Each hard piece holds roots distinct from those found: together at most N.
  double rest[N];
  const int more = CriticalPointRoots<N>(p, hard, hard_count, rest);
  int total = found;
  for (int i = 0; i < more && total < N; ++i) roots[total++] = rest[i];
  return total;
}

constexpr OpenInterval kWholeLine = {-std::numeric_limits<double>::infinity(),
                                     std::numeric_limits<double>::infinity()};

inline bool Inside(const OpenInterval* intervals, int count, double x) {
  for (int i = 0; i < count; ++i) {
    if (x > intervals[i].lo && x < intervals[i].hi) return true;
  }
  return false;
}
// Keeps the n roots that lie inside the intervals, in order; returns how many.
inline int KeepInside(const OpenInterval* intervals, int count, double* roots, int n) {
  int kept = 0;
  for (int i = 0; i < n; ++i) {
    if (Inside(intervals, count, roots[i])) roots[kept++] = roots[i];
  }
  return kept;
}

// The scaled front end of both solvers: finiteness, degree drop, exact zero roots, and the
// substitution x = 2^E t (2^E a root bound) with coefficients scaled to max-norm in [1, 2), both
// by exact powers of two, so that neither changes a digit and the roots of t lie in (-1, 1).
// solve(p, m, scaled_intervals, scaled_count, roots) finds those of the scaled polynomial of
// degree m >= 2 inside the intervals of t (those of x scaled alike and cut to [-1, 1]); roots
// outside the intervals may come back and are dropped.
template <class Solve>
int SolveScaled(const double* c, int degree, const OpenInterval* intervals, int count,
                double* roots, const Solve& solve) {
  double finite = 0.0;
  for (int i = 0; i <= degree; ++i) finite += c[i] * 0.0;  // NaN iff a c[i] is NaN or infinite.
  if (finite != 0.0) return 0;

  const int n = EffectiveDegree(c, degree);
  if (n == 0) return 0;  // A constant (or zero): no isolated roots.

  // Exact roots at zero: strip the factor x^low.
  int low = 0;
  while (low < n && c[low] == 0.0) ++low;
  const int m = n - low;

  int found = 0;
  if (m == 1) {
    roots[found++] = -c[low] / c[low + 1];
  } else if (m >= 2) {
    const int e = RootBoundExponent(c + low, m);
    int top = std::numeric_limits<int>::min();
    for (int i = 0; i <= m; ++i) {
      const double v = std::abs(c[low + i]);
      if (v != 0.0) top = std::max(top, (v >= 0x1p-1022 ? Exponent(v) : std::ilogb(v)) + i * e);
    }
    double p[kMaxN + 1];
    for (int i = 0; i <= m; ++i) p[i] = TimesPowerOfTwo(c[low + i], i * e - top);
    OpenInterval scaled[kMaxOpenIntervals] = {};
    int scaled_count = 0;
    for (int i = 0; i < count; ++i) {
      const double lo = Max(TimesPowerOfTwo(intervals[i].lo, -e), -1.0);
      const double hi = Min(TimesPowerOfTwo(intervals[i].hi, -e), 1.0);
      if (lo < hi) scaled[scaled_count++] = {lo, hi};
    }
    found = solve(p, m, scaled, scaled_count, roots);
    for (int i = 0; i < found; ++i) roots[i] = TimesPowerOfTwo(roots[i], e);
  }
  found = KeepInside(intervals, count, roots, found);
  // Insert the zero root (p(0) = p[0] != 0, so it is not among the others) and sort.
  if (low > 0 && Inside(intervals, count, 0.0)) roots[found++] = 0.0;
  for (int i = 1; i < found; ++i) {
    const double v = roots[i];
    int j = i - 1;
    for (; j >= 0 && roots[j] > v; --j) roots[j + 1] = roots[j];
    roots[j + 1] = v;
  }
  // A root on an interval end may be reported by both neighbours.
  int unique = 0;
  for (int i = 0; i < found; ++i) {
    if (unique == 0 || roots[i] != roots[unique - 1]) roots[unique++] = roots[i];
  }
  return unique;
}

// The solvers of SolveScaled by degree (Sturm reads no intervals: it finds every root). Function
// objects, which `flatten` inlines into each entry point's copies (a function pointer it does not).
struct SturmOfDegree {
  int operator()(const double* p, int m, const OpenInterval*, int, double* out) const {
    switch (m) {
      case 2:
        return SturmRoots<2>(p, out);
      case 3:
        return SturmRoots<3>(p, out);
      case 4:
        return SturmRoots<4>(p, out);
      case 5:
        return SturmRoots<5>(p, out);
      case 6:
        return SturmRoots<6>(p, out);
      case 7:
        return SturmRoots<7>(p, out);
      case 8:
        return SturmRoots<8>(p, out);
    }
    return 0;
  }
};
template <bool kFewRoots>
struct CriticalPointsOfDegree {
  int operator()(const double* p, int m, const OpenInterval* intervals, int count,
                 double* out) const {
    switch (m) {
      case 2:
        return SolveQuadratic(p, out);
      case 3:
        return SolveCubic(p, out);
      case 4:
        return SolveQuartic(p, out);
      case 5:
        return kFewRoots ? FewRoots<5>(p, intervals, count, out)
                         : CriticalPointRoots<5>(p, intervals, count, out);
      case 6:
        return kFewRoots ? FewRoots<6>(p, intervals, count, out)
                         : CriticalPointRoots<6>(p, intervals, count, out);
    }
    return 0;
  }
};

template <bool kFewRoots>
int CriticalPointsIn(const double* c, int degree, const OpenInterval* intervals, int count,
                     double* roots) {
  if (c == nullptr || roots == nullptr || degree < 0 || degree > kMaxCriticalPointDegree) return 0;
  if (intervals == nullptr || count < 0 || count > kMaxOpenIntervals) return 0;
  return SolveScaled(c, degree, intervals, count, roots, CriticalPointsOfDegree<kFewRoots>());
}

}  // namespace

PLUMB_HOT_PATH int SolveSturm(const double* c, int degree, double* roots) {
  if (c == nullptr || roots == nullptr || degree < 0 || degree > kMaxSturmDegree) return 0;
  return SolveScaled(c, degree, &kWholeLine, 1, roots, SturmOfDegree());
}

PLUMB_HOT_PATH int SolveByCriticalPointsIn(const double* c, int degree,
                                           const OpenInterval* intervals, int count,
                                           double* roots) {
  return CriticalPointsIn<true>(c, degree, intervals, count, roots);
}

PLUMB_HOT_PATH int SolveByCriticalPoints(const double* c, int degree, double* roots) {
  return CriticalPointsIn<false>(c, degree, &kWholeLine, 1, roots);
}

}  // namespace plumb::poly
