#include "lib/robust/pair_refine.h"

#include <algorithm>
#include <cmath>

#include "solvers/gravity.h"

namespace plumb::robust {
namespace {

constexpr double kBehindResidual = 1000.0;  // [px] per coordinate for a point behind a camera.

// Column of each parameter, -1 when the camera model fixes it. Shared unknowns use one column.
struct Columns {
  int rotation = 1;  // 1 (yaw) or 3 (rotation increment), starting at column 0.
  int log_f1 = -1, log_f2 = -1, lambda1 = -1, lambda2 = -1;
  int size = 1;
};

Columns ColumnsOf(const RefineProblem& p) {
  Columns c;
  c.rotation = p.yaw_only ? 1 : 3;
  int next = c.rotation;
  const CameraModel m = p.camera;
  if (HasUnknownFocal(m)) {
    c.log_f1 = next++;
    c.log_f2 = IsVarying(m) ? next++ : c.log_f1;
  }
  if (HasDistortion(m)) {
    c.lambda1 = next++;
    c.lambda2 = m == CameraModel::kVarying ? next++ : c.lambda1;
  }
  c.size = next;
  return c;
}

Mat3 Skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Mat3 Exp(const Vec3& omega) {
  const double angle = omega.norm();
  if (angle < 1e-300) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix();
}

// One direction of the transfer: x_from (distorted) through R_to_from into the other image.
// Fills the 2-vector residual and the derivatives the caller maps onto parameters.
//
// The source ray is kept homogeneous, a = [x_from, f_from (1 + mu_from |x_from|^2)] (the
// undistorted ray [u / f_from, 1] times f_from (1 + mu_from |x_from|^2)): the projection only sees
// a's direction, so the scale costs nothing and saves the divisions, which bound the speed here.
struct TransferDerivatives {
  Eigen::Matrix<double, 2, 3> d_b;  // d residual / d b, b = R a (rotated ray).
  Vec3 b;
  Vec3 a;
  Vec2 d_log_f_to;  // d residual / d log f of the target camera.
  Vec2 d_mu_to;     // d residual / d mu of the target camera.
  // d a / d log f_from = [0, 0, a_z] and d a / d mu_from = [0, 0, f_from |x_from|^2].
  double d_az_mu_from;
};

// Without distortion (distorted == false) the division-model steps and their derivatives are
// skipped: they are the identity there.
bool Transfer(const Mat3& R_to_from, const Vec2& x_from, const Vec2& x_to, double f_from,
              double f_to, double mu_from, double mu_to, bool distorted, Vec2* residual,
              TransferDerivatives* d) {
  const double rho = distorted ? x_from.squaredNorm() : 0.0;
  const double w = distorted ? 1.0 + mu_from * rho : 1.0;
  const Vec3 a(x_from.x(), x_from.y(), f_from * w);
  const Vec3 b = R_to_from * a;
  if (!(b.z() * w > 0)) return false;  // f_from > 0: the undistorted ray is behind the target.
  const double inv_z = f_to / b.z();
  const Vec2 v = b.head<2>() * inv_z;
  Eigen::Matrix<double, 2, 3> dv_db;
  if (d != nullptr) {
    dv_db << inv_z, 0, -v.x() / b.z(), 0, inv_z, -v.y() / b.z();
    d->a = a;
    d->b = b;
  }
  if (!distorted) {
    *residual = v - x_to;
    if (d != nullptr) {
      d->d_b = dv_db;
      d->d_log_f_to = v;
      d->d_az_mu_from = 0;
    }
    return true;
  }
  const double s = v.squaredNorm();
  const double q = 1.0 - 4.0 * mu_to * s;
  if (!(q > 0)) return false;
  const double sq = std::sqrt(q);
  if (d == nullptr) {
    *residual = v * (2.0 / (1.0 + sq)) - x_to;
    return true;
  }
  // One division gives both 1 / (1 + sq) and k = 1 / ((1 + sq)^2 sq).
  const double t = 1.0 / ((1.0 + sq) * sq);
  const double h = t * sq;
  const double g = 2.0 * h;
  const double k = h * t;
  *residual = g * v - x_to;
  const double dg_ds = 4.0 * mu_to * k;
  const Eigen::Matrix2d d_v = g * Eigen::Matrix2d::Identity() + 2.0 * dg_ds * v * v.transpose();
  d->d_b = d_v * dv_db;
  d->d_log_f_to = d_v * v;
  d->d_az_mu_from = f_from * rho;
  d->d_mu_to = v * (4.0 * s * k);
  return true;
}

}  // namespace

int RefineParameterCount(const RefineProblem& problem) { return ColumnsOf(problem).size; }

namespace {

using PointJacobian = Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, 7>;

// What every correspondence of one evaluation shares.
struct ModelTerms {
  Columns c;
  double mu1, mu2;
  Mat3 Rt;
  Vec3 gravity_axis;  // Ry's axis in camera 2.
  bool distorted;     // The camera model has distortion, or the model a non-zero lambda.
};

ModelTerms TermsOf(const RefineProblem& p, const PairModel& m) {
  return {ColumnsOf(p),
          m.lambda1 / (p.scales.s1 * p.scales.s1),
          m.lambda2 / (p.scales.s2 * p.scales.s2),
          m.R_2_from_1.transpose(),
          p.R2_align.row(1).transpose(),
          HasDistortion(p.camera) || m.lambda1 != 0 || m.lambda2 != 0};
}

// Residuals of correspondence k (forward x, y, backward x, y) and, when J is not null, their
// derivatives; a point behind a camera gets constant residuals and a zero Jacobian. Jacobian:
// PointJacobian, or a fixed 4 x N matrix for N parameters (unrolled products in Linearize).
template <class Jacobian>
void PointResidual(const RefineProblem& p, const PairModel& m, const ModelTerms& t, int k,
                   Eigen::Vector4d* r, Jacobian* J) {
  const Vec2& x1 = p.x1[p.indices[k]];
  const Vec2& x2 = p.x2[p.indices[k]];
  const Mat3& R = m.R_2_from_1;
  TransferDerivatives df, db;
  Vec2 forward, backward;
  const bool ok =
      Transfer(R, x1, x2, m.f1, m.f2, t.mu1, t.mu2, t.distorted, &forward, J ? &df : nullptr) &&
      Transfer(t.Rt, x2, x1, m.f2, m.f1, t.mu2, t.mu1, t.distorted, &backward, J ? &db : nullptr);
  if (J != nullptr) J->setZero(4, t.c.size);
  if (!ok) {
    r->setConstant(kBehindResidual);
    return;
  }
  r->head<2>() = forward;
  r->tail<2>() = backward;
  if (J == nullptr) return;
  auto jf = J->template topRows<2>();
  auto jb = J->template bottomRows<2>();
  // Rotation R <- Exp(omega) R: b moves by -[b]x omega, the backward ray by R^T [a']x omega.
  const Mat3 dbf_domega = -Skew(df.b);
  const Mat3 dbb_domega = t.Rt * Skew(db.a);
  if (p.yaw_only) {
    jf.col(0) = df.d_b * (dbf_domega * t.gravity_axis);
    jb.col(0) = db.d_b * (dbb_domega * t.gravity_axis);
  } else if constexpr (Jacobian::ColsAtCompileTime == Eigen::Dynamic ||
                       Jacobian::ColsAtCompileTime >= 3) {  // A free rotation has 3 columns.
    jf.template leftCols<3>() = df.d_b * dbf_domega;
    jb.template leftCols<3>() = db.d_b * dbb_domega;
  }
  const Columns& c = t.c;
  const double s1 = p.scales.s1, s2 = p.scales.s2;
  // The source's focal and mu move only a_z, so b by a column of the rotation.
  const Vec2 df_daz = df.d_b * R.col(2);
  const Vec2 db_daz = db.d_b * t.Rt.col(2);
  if (c.log_f1 >= 0) {
    jf.col(c.log_f1) += df_daz * df.a.z();
    jb.col(c.log_f1) += db.d_log_f_to;
    jf.col(c.log_f2) += df.d_log_f_to;
    jb.col(c.log_f2) += db_daz * db.a.z();
  }
  if (c.lambda1 >= 0) {
    jf.col(c.lambda1) += df_daz * (df.d_az_mu_from / (s1 * s1));
    jb.col(c.lambda1) += db.d_mu_to / (s1 * s1);
    jf.col(c.lambda2) += df.d_mu_to / (s2 * s2);
    jb.col(c.lambda2) += db_daz * (db.d_az_mu_from / (s2 * s2));
  }
}

double Cost(const RefineProblem& p, const PairModel& m) {
  const ModelTerms t = TermsOf(p, m);
  double cost = 0;
  Eigen::Vector4d r;
  for (int k = 0; k < p.count; ++k) {
    PointResidual<PointJacobian>(p, m, t, k, &r, nullptr);
    cost += r.squaredNorm();
  }
  return cost;
}

// Normal equations J^T J, J^T r and the cost, accumulated point by point without storing J; N
// parameters as a compile-time size, so that Eigen unrolls the small products.
template <int N>
double LinearizeFixed(const RefineProblem& p, const PairModel& m, const ModelTerms& t,
                      Eigen::MatrixXd* A, Eigen::VectorXd* g) {
  Eigen::Matrix<double, N, N> JtJ = Eigen::Matrix<double, N, N>::Zero();
  Eigen::Matrix<double, N, 1> Jtr = Eigen::Matrix<double, N, 1>::Zero();
  double cost = 0;
  Eigen::Vector4d r;
  Eigen::Matrix<double, 4, N> J;
  for (int k = 0; k < p.count; ++k) {
    PointResidual(p, m, t, k, &r, &J);
    cost += r.squaredNorm();
    JtJ.noalias() += J.transpose() * J;
    Jtr.noalias() += J.transpose() * r;
  }
  // Copied element-wise: GCC 12 warns (-Warray-bounds) about Eigen's packet copy of a 1x1.
  A->resize(N, N);
  g->resize(N);
  std::copy(JtJ.data(), JtJ.data() + N * N, A->data());
  std::copy(Jtr.data(), Jtr.data() + N, g->data());
  return cost;
}

double Linearize(const RefineProblem& p, const PairModel& m, Eigen::MatrixXd* A,
                 Eigen::VectorXd* g) {
  const ModelTerms t = TermsOf(p, m);
  switch (t.c.size) {  // 1 (yaw) or 3 (rotation), plus up to two focals and two lambdas.
    case 1:
      return LinearizeFixed<1>(p, m, t, A, g);
    case 2:
      return LinearizeFixed<2>(p, m, t, A, g);
    case 3:
      return LinearizeFixed<3>(p, m, t, A, g);
    case 4:
      return LinearizeFixed<4>(p, m, t, A, g);
    case 5:
      return LinearizeFixed<5>(p, m, t, A, g);
    case 6:
      return LinearizeFixed<6>(p, m, t, A, g);
    default:
      return LinearizeFixed<7>(p, m, t, A, g);
  }
}

}  // namespace

void TransferResiduals(const RefineProblem& p, const PairModel& m, Eigen::VectorXd* r,
                       Eigen::MatrixXd* J) {
  const ModelTerms t = TermsOf(p, m);
  r->resize(4 * p.count);
  if (J != nullptr) J->resize(4 * p.count, t.c.size);
  Eigen::Vector4d rk;
  PointJacobian Jk;
  for (int k = 0; k < p.count; ++k) {
    PointResidual(p, m, t, k, &rk, J ? &Jk : nullptr);
    r->segment<4>(4 * k) = rk;
    if (J != nullptr) J->middleRows<4>(4 * k) = Jk;
  }
}

PairModel StepModel(const RefineProblem& p, const PairModel& model, const Eigen::VectorXd& step) {
  const Columns c = ColumnsOf(p);
  PairModel m = model;
  if (p.yaw_only) {
    m.yaw_rad = model.yaw_rad + step[0];
    m.R_2_from_1 = p.R2_align.transpose() * RotationY(m.yaw_rad) * p.R1_align;
  } else {
    m.R_2_from_1 = Exp(step.head<3>()) * model.R_2_from_1;
    m.yaw_rad = YawBetweenAlignments(p.R1_align, p.R2_align, m.R_2_from_1);
  }
  if (c.log_f1 >= 0) {
    m.f1 = model.f1 * std::exp(step[c.log_f1]);
    m.f2 = model.f2 * std::exp(step[c.log_f2]);
  }
  if (c.lambda1 >= 0) {
    m.lambda1 = model.lambda1 + step[c.lambda1];
    m.lambda2 = model.lambda2 + step[c.lambda2];
  }
  m.UpdateHomographies();
  return m;
}

bool RefinePairModel(const RefineProblem& p, PairModel* model) {
  const int n = RefineParameterCount(p);
  if (4 * p.count < n) return false;
  PairModel current = *model;
  Eigen::MatrixXd A;
  Eigen::VectorXd g;
  double cost = Linearize(p, current, &A, &g);
  double mu = 1e-4;
  for (int iteration = 0; iteration < p.max_iterations; ++iteration) {
    bool improved = false;
    double decrease = 0;
    for (int attempt = 0; attempt < 6 && !improved; ++attempt) {
      Eigen::MatrixXd damped = A;
      damped.diagonal() += mu * A.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd step = damped.ldlt().solve(-g);
      if (!step.allFinite()) break;
      const PairModel trial = StepModel(p, current, step);
      const double trial_cost = Cost(p, trial);
      if (trial_cost < cost) {
        decrease = (cost - trial_cost) / cost;
        current = trial;
        cost = trial_cost;
        mu = std::max(mu * 0.1, 1e-12);
        improved = true;
      } else {
        mu *= 10;
      }
    }
    if (!improved || decrease < p.min_relative_decrease) break;
    cost = Linearize(p, current, &A, &g);
  }
  if (!std::isfinite(cost) || !(current.f1 > 0) || !(current.f2 > 0)) return false;
  *model = current;
  return true;
}

bool GaussNewtonStep(const RefineProblem& p, PairModel* model) {
  if (4 * p.count < RefineParameterCount(p)) return false;
  Eigen::MatrixXd A;
  Eigen::VectorXd g;
  Linearize(p, *model, &A, &g);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::VectorXd step = ldlt.solve(-g);
  if (!step.allFinite()) return false;
  const PairModel moved = StepModel(p, *model, step);
  if (!(moved.f1 > 0) || !(moved.f2 > 0)) return false;
  *model = moved;
  return true;
}

}  // namespace plumb::robust
