// H1lambda(G): known focal(s), common unknown division-model distortion, one correspondence.
// Equation: z = f (1 + mu |x|^2) in r = [x, y, z], z2 affine in z1; equal elevations of R1 r1
//   and R2 r2 are a quartic in z1, then the yaw from their horizontal parts (problem of Ding et
//   al., 2021, Sec. 3.3; this elimination is ours: docs/solvers.md).
// Normalisation: pixels divided by focal1; lambda = mu S^2 with S = g.distortion_scale_px.
#pragma once

#include "solvers/types.h"

namespace plumb {

int h1l_gravity(const GravityPair& g, const Vec2& x1, const Vec2& x2, StitchModels* out);

}  // namespace plumb
