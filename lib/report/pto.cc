#include "lib/report/pto.h"

#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cassert>
#include <charconv>
#include <cmath>
#include <numbers>

#include "lib/camera/camera.h"
#include "lib/io/atomic_file.h"
#include "solvers/gravity.h"

// Hugin's orientation convention, from libpano13 (adjust.c SetMakeParams, math.c), whose transform
// stack nona also runs. A panorama pixel goes to a source pixel by:
//   centred canvas coordinates (x right, y down, origin at ((W-1)/2, (H-1)/2)), D = W / hfov;
//   rotate_erect: longitude -= yaw;
//   sphere_tp_erect: longitude phi = x/D, polar angle theta = pi/2 - y/D, the ray
//     (sin theta sin phi, cos theta, sin theta cos phi) = (right, down, forward): our world axes;
//   persp_sphere: ray <- M^T ray with M = SetMatrix(-pitch, 0, -roll) = mx(-pitch) mz(-roll), and
//     libpano's mx(a), mz(c) are the right-handed Rx(-a), Rz(-c), so M = Rx(pitch) Rz(roll);
//   rect_sphere_tp, resize: (x, y) = f' (X/Z, Y/Z), f' = w / (2 tan(v/2));
//   radial: (x, y) *= d + c r + b r^2 + a r^3, r = |(x, y)| / (min(w, h)/2), d = 1 - a - b - c;
//   vert, horiz: + (e, d); then + ((w-1)/2, (h-1)/2) (Hugin's transformImgCoord).
// So ray_in_camera = Rz(r)^T Rx(p)^T Ry(y)^T ray_in_world: R_world_from_camera = Ry(y) Rx(p) Rz(r),
// with positive yaw turning right and positive pitch looking up (Rx(p) takes +z to
// (0, -sin p, cos p)): the sidecar's roll/pitch form of solvers/gravity.h. The radial polynomial
// maps the ideal (destination) radius to the source radius, the direction of our undistorted ->
// distorted pixel mapping (camera::PixelFromRayInCamera).

namespace plumb::report {

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

// Shortest text that reads back to the same double, without exponents (PanoTools' parsers).
std::string Number(double value) {
  if (value == 0.0) return "0";  // Also for -0.
  std::array<char, 400> buffer;
  const auto result =
      std::to_chars(buffer.data(), buffer.data() + buffer.size(), value, std::chars_format::fixed);
  return std::string(buffer.data(), result.ptr);
}

// Source radius [px] of the ray at ideal radius r_ideal_px = f tan(angle), from the camera model.
double DistortedRadius(const camera::Camera& camera, double r_ideal_px) {
  Vec2 pixel;
  if (!PixelFromRayInCamera(camera, Vec3(r_ideal_px / camera.focal_px, 0, 1), &pixel)) return NAN;
  return pixel.x() - camera.principal_point.x();
}

// The largest ideal radius [px] that the image shows, kept inside where the division model is
// monotonic (lambda > 0) and sees less than 90 degrees (lambda < 0): no polynomial follows it
// there.
double MaxIdealRadius(const camera::Camera& camera) {
  double r_px = 0;
  for (const double x : {-0.5, camera.width - 0.5}) {
    for (const double y : {-0.5, camera.height - 0.5}) {
      r_px = std::max(r_px, (Vec2(x, y) - camera.principal_point).norm());
    }
  }
  const double s = camera.distortion_scale_px;
  double q2 = (r_px / s) * (r_px / s);
  if (camera.lambda > 0) q2 = std::min(q2, 0.9 / camera.lambda);
  if (camera.lambda < 0) q2 = std::min(q2, 0.9 / -camera.lambda);
  return s * std::sqrt(q2) / (1.0 + camera.lambda * q2);
}

}  // namespace

PtoLens PtoLensFromCamera(const camera::Camera& camera) {
  PtoLens lens;
  lens.d_px = camera.principal_point.x() - (camera.width - 1) / 2.0;
  lens.e_px = camera.principal_point.y() - (camera.height - 1) / 2.0;
  double focal_px = camera.focal_px;
  if (camera.lambda != 0.0) {
    // Least squares in source pixels, uniform in the ideal radius r over the image, of
    // r (a0 t^3 + b0 t^2 + c0 t + d0), t = r / R. Hugin fixes d = 1 - a - b - c: scaling the ideal
    // radius by k = 1 / s with s Q(s) = 1 (s R maps to R) turns Q into such a polynomial at the
    // focal length k f, with the same residuals.
    const double half_side = std::min(camera.width, camera.height) / 2.0;
    const double r_max = MaxIdealRadius(camera);
    constexpr int kSamples = 256;
    Eigen::Matrix<double, kSamples, 4> A;
    Eigen::Matrix<double, kSamples, 1> rhs;
    for (int k = 0; k < kSamples; ++k) {
      const double r = r_max * (k + 0.5) / kSamples;
      const double t = r / half_side;
      A.row(k) << r * t * t * t, r * t * t, r * t, r;
      rhs(k) = DistortedRadius(camera, r);
    }
    const Eigen::Vector4d q = A.colPivHouseholderQr().solve(rhs);
    double s = 1.0;  // Newton on s Q(s) = 1 from the undistorted answer.
    for (int iteration = 0; iteration < 50; ++iteration) {
      const double value = (((q(0) * s + q(1)) * s + q(2)) * s + q(3)) * s - 1.0;
      const double slope = ((4 * q(0) * s + 3 * q(1)) * s + 2 * q(2)) * s + q(3);
      const double step = value / slope;
      s -= step;
      if (std::abs(step) < 1e-15) break;
    }
    lens.a = q(0) * s * s * s * s;
    lens.b = q(1) * s * s * s;
    lens.c = q(2) * s * s;
    focal_px = camera.focal_px / s;
    // The polynomial as Hugin evaluates it, against the model, on a finer grid.
    const double d = 1.0 - lens.a - lens.b - lens.c;
    for (int k = 0; k <= 4 * kSamples; ++k) {
      const double r = r_max * k / (4.0 * kSamples);
      const double r_hugin = r * focal_px / camera.focal_px;
      const double t = r_hugin / half_side;
      const double fitted = r_hugin * (((lens.a * t + lens.b) * t + lens.c) * t + d);
      lens.max_error_px =
          std::max(lens.max_error_px, std::abs(fitted - DistortedRadius(camera, r)));
    }
  }
  lens.hfov_deg = 2.0 * std::atan(camera.width / (2.0 * focal_px)) * kDegPerRad;
  return lens;
}

PtoAngles PtoAnglesFromRotation(const Mat3& R_world_from_camera) {
  // Row 1 is gravity in the camera frame; the yaw is what remains after removing roll and pitch
  // (so at pitch +-90 degrees, where yaw and roll turn about one axis, the pair stays exact).
  double roll_rad = 0, pitch_rad = 0;
  RollPitchFromGravity(R_world_from_camera.row(1).transpose(), &roll_rad, &pitch_rad);
  const Mat3 Ry = R_world_from_camera * AlignmentFromRollPitch(roll_rad, pitch_rad).transpose();
  PtoAngles angles;
  angles.yaw_deg = std::atan2(Ry(0, 2), Ry(0, 0)) * kDegPerRad;
  angles.pitch_deg = pitch_rad * kDegPerRad;
  angles.roll_deg = roll_rad * kDegPerRad;
  return angles;
}

PtoProject MakePtoProject(const alignment::AlignedPanorama& panorama,
                          const std::vector<std::string>& files,
                          const std::vector<alignment::VerifiedPair>& pairs,
                          int max_points_per_pair, double max_error_px) {
  PtoProject project;
  std::vector<int> local(files.size(), -1);  // Input image -> index in the project.
  project.images.reserve(panorama.images.size());
  for (size_t k = 0; k < panorama.images.size(); ++k) {
    assert(panorama.images[k] >= 0 && static_cast<size_t>(panorama.images[k]) < files.size());
    local[panorama.images[k]] = static_cast<int>(k);
    project.images.push_back({files[panorama.images[k]], panorama.cameras[k]});
  }
  const auto in_panorama = [&](int image) {
    return image >= 0 && static_cast<size_t>(image) < local.size() && local[image] >= 0;
  };
  // A pixel of `from` through both cameras lands within max_error_px of its match in `to`.
  const auto transfers = [&](const camera::Camera& from, const camera::Camera& to,
                             const Vec2& x_from, const Vec2& x_to) {
    const Vec3 ray_in_to = to.R_world_from_camera.transpose() * from.R_world_from_camera *
                           camera::RayInCameraFromPixel(from, x_from);
    Vec2 x;
    return camera::PixelFromRayInCamera(to, ray_in_to, &x) &&
           (x - x_to).squaredNorm() < max_error_px * max_error_px;
  };
  for (const alignment::VerifiedPair& pair : pairs) {
    if (!in_panorama(pair.image_a) || !in_panorama(pair.image_b)) continue;
    const camera::Camera& a = project.images[local[pair.image_a]].camera;
    const camera::Camera& b = project.images[local[pair.image_b]].camera;
    std::vector<int> agreed;
    for (size_t i = 0; i < std::min(pair.inliers_a_px.size(), pair.inliers_b_px.size()); ++i) {
      const Vec2& xa = pair.inliers_a_px[i];
      const Vec2& xb = pair.inliers_b_px[i];
      if (transfers(a, b, xa, xb) && transfers(b, a, xb, xa)) agreed.push_back(static_cast<int>(i));
    }
    const int n = static_cast<int>(agreed.size());
    const int count = std::min(n, std::max(max_points_per_pair, 0));
    for (int j = 0; j < count; ++j) {
      const int i = agreed[static_cast<long long>(j) * n / count];
      project.control_points.push_back(
          {local[pair.image_a], local[pair.image_b], pair.inliers_a_px[i], pair.inliers_b_px[i]});
    }
  }
  return project;
}

std::string PtoText(const PtoProject& project, std::string* error) {
  const auto fail = [&](const std::string& message) {
    *error = message;
    return std::string();
  };
  // p-line projection codes of PanoTools (PTmender's list) and the largest field of view each
  // can show.
  struct Projection {
    const char* name;
    int code;
    double max_hfov_deg;
  };
  static constexpr Projection kProjections[] = {{"rectilinear", 0, 179.9},
                                                {"cylindrical", 1, 360},
                                                {"equirectangular", 2, 360},
                                                {"stereographic", 4, 359.9}};
  const Projection* projection = nullptr;
  for (const Projection& candidate : kProjections) {
    if (project.projection == candidate.name) projection = &candidate;
  }
  if (projection == nullptr) {
    return fail("unknown projection \"" + project.projection +
                "\" (expected equirectangular, cylindrical, rectilinear or stereographic)");
  }
  if (!(project.hfov_deg > 0 && project.hfov_deg <= projection->max_hfov_deg)) {
    return fail("canvas field of view " + Number(project.hfov_deg) + " deg is out of range for " +
                project.projection);
  }
  if (project.images.empty()) return fail("no images");
  int width = project.width, height = project.height;
  if (width == 0 && height == 0 && project.projection == "equirectangular") {
    double focal_px = 0;
    for (const PtoImage& image : project.images) {
      focal_px = std::max(focal_px, image.camera.focal_px);
    }
    width = static_cast<int>(std::lround(project.hfov_deg / kDegPerRad * focal_px));
    height = static_cast<int>(std::lround(std::numbers::pi * focal_px));
  }
  if (width <= 0 || height <= 0) {
    return fail("canvas size " + std::to_string(project.width) + " x " +
                std::to_string(project.height) + " must be positive");
  }

  std::string text =
      "# hugin project file\n"
      "#hugin_ptoversion 2\n"
      "p f" +
      std::to_string(projection->code) + " w" + std::to_string(width) + " h" +
      std::to_string(height) + " v" + Number(project.hfov_deg) +
      " E0 R0 n\"TIFF_m c:LZW r:CROP\"\n"
      "m i0\n"
      "\n# image lines\n";
  for (size_t i = 0; i < project.images.size(); ++i) {
    const PtoImage& image = project.images[i];
    const camera::Camera& camera = image.camera;
    const std::string where = "image " + std::to_string(i) + " (" + image.file + ")";
    if (image.file.empty() || image.file.find_first_of("\"\n\r") != std::string::npos) {
      return fail(where + ": a file name must be non-empty, without quotes or line breaks");
    }
    if (camera.width <= 0 || camera.height <= 0 || !(camera.focal_px > 0) ||
        !std::isfinite(camera.focal_px) || !camera.principal_point.allFinite() ||
        !std::isfinite(camera.lambda) || !(camera.distortion_scale_px > 0)) {
      return fail(where + ": invalid camera intrinsics");
    }
    const Mat3& R = camera.R_world_from_camera;
    if (!R.allFinite() || (R * R.transpose() - Mat3::Identity()).norm() > 1e-6 ||
        R.determinant() < 0) {
      return fail(where + ": R_world_from_camera is not a rotation");
    }
    const PtoLens lens = PtoLensFromCamera(camera);
    const PtoAngles angles = PtoAnglesFromRotation(R);
    if (!std::isfinite(lens.hfov_deg + lens.a + lens.b + lens.c)) {
      return fail(where + ": no PanoTools lens fits its distortion");
    }
    // Hugin's own i-line layout; photometric variables neutral.
    text += "#-hugin  cropFactor=1\ni w" + std::to_string(camera.width) + " h" +
            std::to_string(camera.height) + " f0 v" + Number(lens.hfov_deg) +
            " Ra0 Rb0 Rc0 Rd0 Re0 Eev0 Er1 Eb1 r" + Number(angles.roll_deg) + " p" +
            Number(angles.pitch_deg) + " y" + Number(angles.yaw_deg) +
            " TrX0 TrY0 TrZ0 Tpy0 Tpp0 j0 a" + Number(lens.a) + " b" + Number(lens.b) + " c" +
            Number(lens.c) + " d" + Number(lens.d_px) + " e" + Number(lens.e_px) +
            " g0 t0 Va1 Vb0 Vc0 Vd0 Vx0 Vy0 Vm5 n\"" + image.file + "\"\n";
  }
  // Orientations of all but the first image (which fixes the frame) are free for Hugin's
  // optimiser; the lenses stay as registered.
  text += "\n# specify variables that should be optimized\n";
  for (size_t i = 1; i < project.images.size(); ++i) {
    for (const char* variable : {"y", "p", "r"})
      text += "v " + (variable + std::to_string(i)) + "\n";
  }
  text += "v\n\n# control points\n";
  const int n = static_cast<int>(project.images.size());
  for (size_t k = 0; k < project.control_points.size(); ++k) {
    const PtoControlPoint& point = project.control_points[k];
    if (point.image_a < 0 || point.image_a >= n || point.image_b < 0 || point.image_b >= n ||
        point.image_a == point.image_b || !point.a_px.allFinite() || !point.b_px.allFinite()) {
      return fail("control point " + std::to_string(k) + ": images " +
                  std::to_string(point.image_a) + ", " + std::to_string(point.image_b) +
                  " must be two different images of the project, pixels finite");
    }
    text += "c n" + std::to_string(point.image_a) + " N" + std::to_string(point.image_b) + " x" +
            Number(point.a_px.x()) + " y" + Number(point.a_px.y()) + " X" + Number(point.b_px.x()) +
            " Y" + Number(point.b_px.y()) + " t0\n";
  }
  return text;
}

io::IoStatus WritePto(const std::filesystem::path& path, const PtoProject& project,
                      bool overwrite) {
  std::string error;
  const std::string text = PtoText(project, &error);
  if (text.empty()) return io::IoStatus::Error(path.string() + ": " + error);
  return io::WriteFileAtomically(path, text, overwrite);
}

}  // namespace plumb::report
