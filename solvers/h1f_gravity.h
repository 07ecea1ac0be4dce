// H1f(G): common unknown focal f1 = f2 = f, no distortion, one correspondence.
// Equation: equal elevations of u = R1 [x1, y1, f] and v = R2 [x2, y2, f], (u_y^2 |v|^2 =
//   v_y^2 |u|^2, a quartic in f), then the yaw from their horizontal parts (problem of Ding et
//   al., ICCV 2021, Sec. 3.2; this elimination is ours: docs/solvers.md).
// Normalisation: pixels divided by the largest coordinate of the correspondence.
#pragma once

#include "solvers/types.h"

namespace plumb {

int h1f_gravity(const GravityPair& g, const Vec2& x1, const Vec2& x2, StitchModels* out);

}  // namespace plumb
