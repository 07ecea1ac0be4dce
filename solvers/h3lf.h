// H3lambdaf: pure rotation with a common unknown focal f and a common division-model distortion
// from three correspondences.
// Equation: with mu the distortion in the sample's scale and u = f^2, the ray of a distorted point
//   x is [x, y, f (1 + mu |x|^2)], so the dot products of rays involve only (u, mu):
//   <r_i, r_j> = x_i . x_j + u w_i w_j, w = 1 + mu |x|^2. A rotation keeps the angle of each pair:
//   <r1_i, r1_j>^2 |r2_i|^2 |r2_j|^2 = <r2_i, r2_j>^2 |r1_i|^2 |r1_j|^2. The u^4 terms cancel, so
//   pairs (0, 1) and (0, 2) are cubics in u whose u^k coefficient has degree 2k in mu; their
//   resultant in u (the determinant of the 3x3 Bezout matrix) is isobaric of weight 9: a
//   polynomial of degree 18 in mu, the literature's 18 solutions. Its real roots (eigenvalues of
//   the companion matrix) give u from the Bezout null vector [1, u, u^2]; Newton on the two
//   equations polishes (u, mu). Kept: u > 0, all rays in front (w > 0 in both images), and after
//   the Kabsch rotation of the three unit rays every ray within 0.05 rad of its partner, which
//   rejects the sign-flipped cosines of the squared equations and roots that fail pair (1, 2)
//   (the redundant equation: 6 equations, 5 unknowns).
// Solution count: the resultant has degree 18 for generic samples (a degree drop means roots at
//   infinity), matching the literature. On the paper's synthetic set-up usually 10-14 of the 18
//   are real (3-18 seen), but the squared equations admit sign-flipped cosines and the third pair
//   must hold too: 1.2 solutions per sample survive on average (at most 7 in 10,000), so the 12
//   slots of StitchModels suffice (more would be dropped).
// Point 0 of the pairs (the hub) is the sample point farthest from the centre: a point at the
//   centre gives a pair free of f (u^3 times a constraint on mu alone), a degeneracy of this
//   formulation (rejected), and nearby points condition it poorly.
// Normalisation: pixels divided by the largest coordinate k of the sample (mu = lambda k^2 / S^2);
//   the companion matrix in mu / 2^e with 2^e about the roots' geometric mean.
// Paper: Jin, CVPR 2008, "A three-point minimal solution for panoramic stitching with lens
//   distortion"; Byrod, Brown and Astrom, BMVC 2009, "Minimal solutions for panoramic stitching
//   with radial distortion" (up to 18 solutions). The resultant elimination is ours.
#pragma once

#include "solvers/types.h"

namespace plumb {

// x1, x2: distorted centred pixels of one camera (common focal and distortion);
// distortion_scale_px: S of CONVENTIONS, in which lambda1 = lambda2 is returned. The models hold
// R_2_from_1, H_2_from_1 = K R K^-1 (undistorted centred pixels, see h2.h), f1 = f2 [px] and the
// lambdas. Returns the number of solutions (up to 12), 0 on degeneracy (a non-finite input,
// S <= 0, coincident points in either image, a point at the principal point, a vanishing
// resultant).
int h3lf(double distortion_scale_px, const Vec2 x1[3], const Vec2 x2[3], StitchModels* out);

}  // namespace plumb
