#include "lib/robust/pair_model.h"

#include <algorithm>
#include <cmath>

namespace plumb::robust {
const char* CameraModelName(CameraModel model) {
  switch (model) {
    case CameraModel::kCalibrated:
      return "calibrated";
    case CameraModel::kFocal:
      return "focal";
    case CameraModel::kDistortion:
      return "distortion";
    case CameraModel::kFocalDistortion:
      return "focal+distortion";
    case CameraModel::kVaryingFocal:
      return "varying-focal";
    case CameraModel::kVarying:
      return "varying";
  }
  return "?";
}

bool ParseCameraModel(const std::string& name, CameraModel* model) {
  for (CameraModel m :
       {CameraModel::kCalibrated, CameraModel::kFocal, CameraModel::kDistortion,
        CameraModel::kFocalDistortion, CameraModel::kVaryingFocal, CameraModel::kVarying}) {
    if (name == CameraModelName(m)) {
      *model = m;
      return true;
    }
  }
  return false;
}

bool HasUnknownFocal(CameraModel model) {
  return model == CameraModel::kFocal || model == CameraModel::kFocalDistortion ||
         model == CameraModel::kVaryingFocal || model == CameraModel::kVarying;
}

bool HasDistortion(CameraModel model) {
  return model == CameraModel::kDistortion || model == CameraModel::kFocalDistortion ||
         model == CameraModel::kVarying;
}

bool IsVarying(CameraModel model) {
  return model == CameraModel::kVaryingFocal || model == CameraModel::kVarying;
}

void PairModel::UpdateHomographies() {
  // H = K2 R K1^-1 with K = diag(f, f, 1); its inverse is K1 R^T K2^-1.
  H_2_from_1 = R_2_from_1;
  H_2_from_1.row(0) *= f2;
  H_2_from_1.row(1) *= f2;
  H_2_from_1.col(0) /= f1;
  H_2_from_1.col(1) /= f1;
  H_1_from_2 = R_2_from_1.transpose();
  H_1_from_2.row(0) *= f1;
  H_1_from_2.row(1) *= f1;
  H_1_from_2.col(0) /= f2;
  H_1_from_2.col(1) /= f2;
}

MatchColumns ToColumns(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2) {
  const int n = static_cast<int>(x1.size());
  MatchColumns c;
  c.x1.resize(n);
  c.y1.resize(n);
  c.x2.resize(n);
  c.y2.resize(n);
  for (int i = 0; i < n; ++i) {
    c.x1[i] = x1[i].x();
    c.y1[i] = x1[i].y();
    c.x2[i] = x2[i].x();
    c.y2[i] = x2[i].y();
  }
  c.r1 = c.x1.square() + c.y1.square();
  c.r2 = c.x2.square() + c.y2.square();
  return c;
}

namespace {

// Matches per block: the block's arrays live on the stack and stay in L1.
constexpr int kBlock = 128;
using Block = Eigen::Array<double, Eigen::Dynamic, 1, 0, kBlock, 1>;
using Column = Eigen::Map<const Eigen::ArrayXd>;

// TransferPoint for a block of matches: the homogeneous image m = H [x; 1 + mu_from |x|^2] and its
// denominator, x_to = m_xy / den. in_front > 0 and range >= 0 where TransferPoint succeeds.
template <bool kDistorted>
void TransferBlock(const Mat3& H, double mu_from, double mu_to, const Column& x, const Column& y,
                   const Column& r, Block* mx, Block* my, Block* den, Block* in_front,
                   Block* range) {
  if constexpr (kDistorted) {
    const Block w = 1.0 + mu_from * r;
    *mx = H(0, 0) * x + H(0, 1) * y + H(0, 2) * w;
    *my = H(1, 0) * x + H(1, 1) * y + H(1, 2) * w;
    const Block mz = H(2, 0) * x + H(2, 1) * y + H(2, 2) * w;
    *in_front = mz * w;
    *range = mz.square() - (4.0 * mu_to) * (mx->square() + my->square());
    // m_z / 2 + copysign(sqrt(range), m_z) / 2: TransferPoint's closed-form distortion.
    const Block half_root = 0.5 * range->max(0.0).sqrt();
    *den = 0.5 * mz + (mz < 0).select(-half_root, half_root);
  } else {
    *mx = H(0, 0) * x + H(0, 1) * y + H(0, 2);
    *my = H(1, 0) * x + H(1, 1) * y + H(1, 2);
    *den = H(2, 0) * x + H(2, 1) * y + H(2, 2);
    *in_front = *den;
    range->setZero(x.size());
  }
}

template <bool kDistorted>
void ErrorsOfBlock(const PairModel& model, double mu1, double mu2, const MatchColumns& c, int begin,
                   int count, double* errors) {
  const Column x1(c.x1.data() + begin, count), y1(c.y1.data() + begin, count),
      r1(c.r1.data() + begin, count);
  const Column x2(c.x2.data() + begin, count), y2(c.y2.data() + begin, count),
      r2(c.r2.data() + begin, count);
  Block fx, fy, fden, ffront, frange, bx, by, bden, bfront, brange;
  TransferBlock<kDistorted>(model.H_2_from_1, mu1, mu2, x1, y1, r1, &fx, &fy, &fden, &ffront,
                            &frange);
  TransferBlock<kDistorted>(model.H_1_from_2, mu2, mu1, x2, y2, r2, &bx, &by, &bden, &bfront,
                            &brange);
  // One division serves both directions.
  const Block inv = 1.0 / (fden * bden);
  const Block fs = bden * inv, bs = fden * inv;
  const Block e = 0.5 * ((fx * fs - x2).square() + (fy * fs - y2).square() +
                         (bx * bs - x1).square() + (by * bs - y1).square());
  Eigen::Map<Eigen::ArrayXd> out(errors, count);
  out = (ffront.min(bfront) > 0 && frange.min(brange) >= 0).select(e, internal::kBehindError2);
}

}  // namespace

void SymmetricTransferErrors2(const PairModel& model, const DistortionScales& scales,
                              const MatchColumns& matches, int begin, int count, double* errors) {
  const double mu1 = model.lambda1 / (scales.s1 * scales.s1);
  const double mu2 = model.lambda2 / (scales.s2 * scales.s2);
  const bool distorted = mu1 != 0 || mu2 != 0;
  for (int done = 0; done < count; done += kBlock) {
    const int size = std::min(kBlock, count - done);
    if (distorted) {
      ErrorsOfBlock<true>(model, mu1, mu2, matches, begin + done, size, errors + done);
    } else {
      ErrorsOfBlock<false>(model, mu1, mu2, matches, begin + done, size, errors + done);
    }
  }
}

}  // namespace plumb::robust
