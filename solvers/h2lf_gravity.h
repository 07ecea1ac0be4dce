// H2lambda-f(G): common unknown focal f and division-model distortion, two correspondences.
// Equation: with tau = f mu, z = f + tau |x|^2, each ray stays in its radial plane: camera 2's
//   give z of both points (so f, tau) as rational in s, camera 1's of point 1 then a sextic (the
//   paper's octic without 1 + s^2; docs/solvers.md); point 2 rejects infeasible roots, one
//   Gauss-Newton step refines the rest (Ding et al., ICCV 2021, Sec. 3.4). Normalisation: pixels
//   divided by the largest coordinate.
#pragma once

#include "solvers/types.h"

namespace plumb {

int h2lf_gravity(const GravityPair& g, const Vec2 x1[2], const Vec2 x2[2], StitchModels* out);

}  // namespace plumb
