// Random vectors drawn in one order on every compiler. C++ leaves open the order in which a call's
// arguments are evaluated: Vec3(d(rng), d(rng), d(rng)) draws its last component first under GCC
// and its first component first under clang, so one seed gave two scenes (and the sanitizer build,
// clang's, other test data). These draw the last component first, as GCC did when the tests'
// bounds were set.
#pragma once

#include <cmath>
#include <random>

#include "solvers/types.h"

namespace plumb::testing {

template <class DistX, class DistY, class Rng>
Vec2 DrawVec2(DistX& x, DistY& y, Rng& rng) {
  const double y_value = y(rng);
  return Vec2(x(rng), y_value);
}

template <class DistX, class DistY, class DistZ, class Rng>
Vec3 DrawVec3(DistX& x, DistY& y, DistZ& z, Rng& rng) {
  const double z_value = z(rng);
  const double y_value = y(rng);
  return Vec3(x(rng), y_value, z_value);
}

// A direction uniform on the sphere.
inline Vec3 RandomUnitVector(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return DrawVec3(normal, normal, normal, rng).normalized();
}

// g tilted by a Gaussian angle (sigma_deg) about a random axis perpendicular to it.
inline Vec3 PerturbDirection(const Vec3& g, double sigma_deg, std::mt19937_64& rng) {
  if (sigma_deg <= 0) return g;
  std::normal_distribution<double> normal(0.0, 1.0);
  const Vec3 axis = g.cross(DrawVec3(normal, normal, normal, rng)).normalized();
  return Eigen::AngleAxisd(sigma_deg * M_PI / 180.0 * normal(rng), axis) * g;
}

}  // namespace plumb::testing
