#include "solvers/h2lf_gravity.h"

#include "solvers/cayley_yaw.h"
#include "solvers/poly/hot_path.h"

namespace plumb {
namespace {

using cayley::Quad;
using cayley::RelativeRotation;
using cayley::TurnY;
using cayley::Yaw;

// n . Ry~(s) u as a quadratic in s, with Ry~ = (1 + s^2) Ry = [1-s^2 0 2s; 0 1+s^2 0; -2s 0 1-s^2].
Quad YawForm(const Vec3& n, const Vec3& u) {
  const double d = n.dot(u);
  Quad q;
  q.c = {d, 2.0 * (n.x() * u.z() - n.z() * u.x()), 2.0 * n.y() * u.y() - d};
  return q;
}

// The sample in the two gravity frames, where Ry(yaw) is all that is left of the rotation. Ray j
// of camera 1 is u_j = P[j] + z_j axis1 (= R1 r1), that of camera 2 is v_j = Q[j] + w_j axis2.
// Whatever its depth, a ray stays in its camera's radial plane (through the optical axis and the
// image point), with normals radial1[j] = P[j] x axis1 and radial2[j] = axis2 x Q[j].
struct Sample {
  Vec3 P[2], axis1, radial1[2];  // Camera 1's side, the one Ry turns.
  Vec3 Q[2], axis2, radial2[2];
  // Camera 1's side turned by Ry(90 degrees): the yaws come out 90 degrees smaller.
  Sample Rotated90() const {
    Sample out = *this;
    const Yaw quarter{0.0, 1.0};
    for (int j = 0; j < 2; ++j) {
      out.P[j] = TurnY(quarter, P[j]);
      out.radial1[j] = TurnY(quarter, radial1[j]);
    }
    out.axis1 = TurnY(quarter, axis1);
    return out;
  }
};

Sample MakeSample(const GravityPair& g, const Vec2* x1, const Vec2* x2) {
  Sample out;
  out.axis1 = g.R1_align.col(2);
  out.axis2 = g.R2_align.col(2);
  for (int j = 0; j < 2; ++j) {
    out.P[j] = g.R1_align.col(0) * x1[j].x() + g.R1_align.col(1) * x1[j].y();
    out.Q[j] = g.R2_align.col(0) * x2[j].x() + g.R2_align.col(1) * x2[j].y();
    out.radial1[j] = out.P[j].cross(out.axis1);
    out.radial2[j] = out.axis2.cross(out.Q[j]);
  }
  return out;
}

// Camera 1's vectors of the sample turned by one yaw into camera 2's gravity frame.
struct Turned {
  Yaw yaw;
  Vec3 P[2], axis1;
};
Turned Turn(const Sample& sample, const Yaw& yaw) {
  return {yaw, {TurnY(yaw, sample.P[0]), TurnY(yaw, sample.P[1])}, TurnY(yaw, sample.axis1)};
}

// Sec. 3.5 with the general path's three equations (camera 2's planes of both points, camera 1's
// plane of point 1): with identity alignments every D_j is -2 s y2_j, Dw is -2 s y1_1 and every N
// is even in s, so the sextic is 4 s^2 (alpha + beta s^2). s = 0 says nothing about the depths;
// s^2 = -alpha / beta gives cos = (alpha + beta) / (beta - alpha), sin = +-2 sqrt(-alpha beta) /
// |beta - alpha| (no division by beta), and the depths pick the sign.
int IdentityYaws(const Vec2* x1, const Vec2* x2, const double* a, const double* b, Yaw yaws[2]) {
  double d[2], e[2];  // N_j = d_j + e_j s^2 and Nw = d_1 - e_1 s^2, point j in d[j - 1].
  for (int j = 0; j < 2; ++j) {
    d[j] = x2[j].x() * x1[j].y() - x2[j].y() * x1[j].x();
    e[j] = x2[j].x() * x1[j].y() + x2[j].y() * x1[j].x();
  }
  const double y1_1 = x1[0].y(), y2_1 = x2[0].y(), y2_2 = x2[1].y();
  const double nw_factor = (a[1] - a[0]) * y2_1 * y2_2;  // (a2 - a1) D1 D2 / (4 s^2)
  const double alpha =
      nw_factor * d[0] - y1_1 * ((a[1] - b[0]) * y2_2 * d[0] + (b[0] - a[0]) * y2_1 * d[1]);
  const double beta =
      -nw_factor * e[0] - y1_1 * ((a[1] - b[0]) * y2_2 * e[0] + (b[0] - a[0]) * y2_1 * e[1]);
  const double product = -alpha * beta, width = beta - alpha;
  if (!(product >= 0) || alpha == 0) return 0;  // Complex yaws, or only s = 0.
  const double c = (alpha + beta) / width, s = 2.0 * std::sqrt(product) / std::abs(width);
  yaws[0] = {c, s};
  yaws[1] = {c, -s};
  return s > 0 ? 2 : 1;
}

}  // namespace

PLUMB_HOT_PATH int h2lf_gravity(const GravityPair& g, const Vec2 x1_px[2], const Vec2 x2_px[2],
                                StitchModels* out) {
  out->Clear();
  if (!(g.distortion_scale_px > 0) || !cayley::ValidInput(g, x1_px, x2_px, 2)) return 0;
  const double scale = cayley::SampleScale(x1_px, x2_px, 2);
  if (!(scale > 0)) return 0;
  const double inverse_scale = 1.0 / scale;
  const Vec2 x1[2] = {x1_px[0] * inverse_scale, x1_px[1] * inverse_scale};
  const Vec2 x2[2] = {x2_px[0] * inverse_scale, x2_px[1] * inverse_scale};
  const double a[2] = {x1[0].squaredNorm(), x1[1].squaredNorm()};
  const double b[2] = {x2[0].squaredNorm(), x2[1].squaredNorm()};
  // Equal radii in image 1 cannot separate f from tau (this includes identical points).
  if (!(std::abs(a[1] - a[0]) > 1e-9 * (a[0] + a[1]))) return 0;
  const double inverse_da = 1.0 / (a[1] - a[0]);
  const double lambda_from_mu = g.distortion_scale_px * g.distortion_scale_px / (scale * scale);
  const Sample sample = MakeSample(g, x1, x2);

  // Positive depths on every sample ray and agreeing directions, read in the gravity frames. The
  // rays m_j = Ry u_j are kept for the refinement, and *exact says whether all agree to rounding.
  const auto feasible_turned = [&](const Turned& t, double f, double tau, Vec3 m[2], bool* exact) {
    if (!(f > 0)) return false;
    *exact = true;
    for (int j = 0; j < 2; ++j) {
      const double z = f + tau * a[j], w = f + tau * b[j];
      if (!(z > 0) || !(w > 0)) return false;
      m[j] = t.P[j] + z * t.axis1;
      const Vec3 v = sample.Q[j] + w * sample.axis2;
      if (!cayley::DirectionsAgree(m[j], v)) return false;
      *exact = *exact && cayley::DirectionsCoincide(m[j], v);
    }
    return true;
  };
  // The same in camera 2's frame, as returned.
  const auto feasible = [&](const Mat3& M, double f, double tau) {
    if (!(f > 0)) return false;
    for (int j = 0; j < 2; ++j) {
      const Vec3 r1(x1[j].x(), x1[j].y(), f + tau * a[j]);
      const Vec3 r2(x2[j].x(), x2[j].y(), f + tau * b[j]);
      if (!cayley::RaysAgree(M, r1, r2)) return false;
    }
    return true;
  };
  // Only feasible roots are refined, by one Gauss-Newton step in (t, f, tau) over rows one and two
  // of both points in camera 2's frame (m = M r1 = R2^T Ry u, dm/dt = 2 g2 x m with g2 = R2^T e_y
  // camera 2's gravity, dm/df = M e3); the refined solution must stay feasible.
  const Vec3 gravity2 = g.R2_align.row(1).transpose();
  const auto emit = [&](const Turned& t, double f, double tau) {
    Vec3 m[2];
    bool exact;
    if (!feasible_turned(t, f, tau, m, &exact)) return;
    Yaw yaw = t.yaw;
    if (exact) {  // Nothing for a step to reduce.
      const double lambda = tau / f * lambda_from_mu;
      cayley::EmitModel(RelativeRotation(g, yaw), yaw, f * scale, f * scale, lambda, lambda, out);
      return;
    }
    cayley::GaussNewton<3> gn;
    const Vec3 m_axis = g.R2_align.transpose() * t.axis1;
    for (int j = 0; j < 2; ++j) {
      const Vec3 m_j = g.R2_align.transpose() * m[j];
      Mat3 dm;
      dm << 2.0 * gravity2.cross(m_j), m_axis, a[j] * m_axis;
      gn.Add(m_j, dm, x2[j], f + tau * b[j], Eigen::RowVector3d(0, 1, b[j]));
    }
    Vec3 step;
    if (gn.Step(&step)) {
      yaw = cayley::Compose(yaw, cayley::YawFromCayley(step[0]));
      f += step[1];
      tau += step[2];
    }
    const Mat3 M = RelativeRotation(g, yaw);
    if (!feasible(M, f, tau)) return;
    const double lambda = tau / f * lambda_from_mu;
    cayley::EmitModel(M, yaw, f * scale, f * scale, lambda, lambda, out);
  };

  // Camera 2's radial planes give z_j = -N_j / D_j (the third rows of r2 x M r1), and camera 1's
  // radial plane of point 1 gives w_1 = -Nw / Dw. With z_j = f + tau a_j and w = f + tau b, the
  // three depths satisfy (a2 - a1) w_1 = (a2 - b1) z_1 + (b1 - a1) z_2: times -Dw D1 D2, a sextic.
  // Its roots are sought only where the three depths are positive, as every solution's are.
  // (Point 2's w_2 from its own radial plane is not among them: it is not the w_2 = f + tau b2
  // that a root gives, and with noise may differ in sign where that is feasible.)
  const auto build = [&](const Sample& s) {
    const Quad numerators[3] = {YawForm(s.radial2[0], s.P[0]), YawForm(s.radial2[1], s.P[1]),
                                YawForm(s.Q[0], s.radial1[0])};
    const Quad denominators[3] = {YawForm(s.radial2[0], s.axis1), YawForm(s.radial2[1], s.axis1),
                                  YawForm(s.axis2, s.radial1[0])};
    const Quad &N0 = numerators[0], &N1 = numerators[1], &Nw = numerators[2];
    const Quad &D0 = denominators[0], &D1 = denominators[1], &Dw = denominators[2];
    const auto depths = (a[1] - b[0]) * (N0 * D1) + (b[0] - a[0]) * (N1 * D0);
    cayley::Restricted<6> out;
    out.p = (a[1] - a[0]) * (Nw * (D0 * D1)) - Dw * depths;
    out.count = cayley::PositiveDepths<3>(numerators, denominators, out.where);
    return out;
  };
  Yaw yaws[cayley::kMaxYaws];
  const bool identity = cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align);
  const int count =
      identity ? IdentityYaws(x1, x2, a, b, yaws) : cayley::CayleyYaws<6>(sample, build, yaws);
  for (int i = 0; i < count; ++i) {
    // Roots with a ray behind camera 1 are rejected before anything else is built.
    const Turned t = Turn(sample, yaws[i]);
    double z[2];
    bool in_front = true;
    for (int j = 0; j < 2 && in_front; ++j) {
      const double D = sample.radial2[j].dot(t.axis1);
      // D is the radial plane's sensitivity to z; near zero the plane says nothing about z.
      in_front = std::abs(D) > 1e-10 * (std::abs(x2[j].x()) + std::abs(x2[j].y())) &&
                 (z[j] = -sample.radial2[j].dot(t.P[j]) / D) > 0;
    }
    if (!in_front) continue;
    const double tau = (z[1] - z[0]) * inverse_da;
    emit(t, z[0] - tau * a[0], tau);
  }
  return out->size;
}

}  // namespace plumb
