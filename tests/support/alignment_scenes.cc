#include "tests/support/alignment_scenes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "solvers/gravity.h"
#include "tests/support/random_vectors.h"
#include "tests/support/synthetic.h"

namespace plumb::testing {
namespace {

double Rad(double deg) { return deg * M_PI / 180.0; }
double Deg(double rad) { return rad * 180.0 / M_PI; }

// A random rotation of Gaussian angle (sigma_deg) about a random axis.
Mat3 RandomSmallRotation(double sigma_deg, std::mt19937_64& rng) {
  const Vec3 axis = RandomUnitVector(rng);
  std::normal_distribution<double> normal(0.0, 1.0);
  return Eigen::AngleAxisd(Rad(sigma_deg) * normal(rng), axis).toRotationMatrix();
}

bool InImage(const camera::Camera& c, const Vec2& p) {
  return p.x() >= 0 && p.y() >= 0 && p.x() <= c.width - 1 && p.y() <= c.height - 1;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double AngleDeg(const Vec3& a, const Vec3& b) {
  return Deg(std::atan2(a.cross(b).norm(), a.dot(b)));
}

}  // namespace

alignment::VerifiedPair MakeScenePair(const AlignmentScene& scene, int a, int b,
                                      const Mat3& R_b_from_a, const RingSceneOptions& options,
                                      std::mt19937_64& rng) {
  const camera::Camera& ca = scene.truth[a];
  const camera::Camera& cb = scene.truth[b];
  std::uniform_real_distribution<double> ux(0, ca.width - 1), uy(0, ca.height - 1);
  std::uniform_real_distribution<double> vx(0, cb.width - 1), vy(0, cb.height - 1);
  std::uniform_real_distribution<double> unit(0, 1);
  // A standard normal scaled: the standard forbids a zero standard deviation (noise-free problems).
  std::normal_distribution<double> standard_normal(0.0, 1.0);
  const auto noise = [&](std::mt19937_64& g) {
    return options.pixel_noise_px * standard_normal(g);
  };
  alignment::VerifiedPair pair;
  pair.image_a = a;
  pair.image_b = b;
  for (int attempt = 0; attempt < 200 * options.points_per_pair &&
                        static_cast<int>(pair.inliers_a_px.size()) < options.points_per_pair;
       ++attempt) {
    const Vec2 xa = DrawVec2(ux, uy, rng);
    Vec2 xb;
    if (!camera::PixelFromRayInCamera(cb, R_b_from_a * camera::RayInCameraFromPixel(ca, xa), &xb) ||
        !InImage(cb, xb))
      continue;
    if (unit(rng) < options.outlier_fraction) xb = DrawVec2(vx, vy, rng);
    pair.inliers_a_px.push_back(xa + DrawVec2(noise, noise, rng));
    pair.inliers_b_px.push_back(xb + DrawVec2(noise, noise, rng));
  }
  if (static_cast<int>(pair.inliers_a_px.size()) < options.min_points) {
    pair.inliers_a_px.clear();
    pair.inliers_b_px.clear();
  }
  pair.num_inliers = static_cast<int>(pair.inliers_a_px.size());
  pair.num_matches = static_cast<int>(pair.num_inliers / 0.7);

  std::normal_distribution<double> normal(0.0, 1.0);
  robust::PairModel& m = pair.model;
  m.R_2_from_1 = RandomSmallRotation(options.model_rotation_noise_deg, rng) * R_b_from_a;
  m.f1 = ca.focal_px * (1 + options.model_focal_noise * normal(rng));
  m.f2 = cb.focal_px * (1 + options.model_focal_noise * normal(rng));
  m.lambda1 = ca.lambda + options.model_lambda_noise * normal(rng);
  m.lambda2 = cb.lambda + options.model_lambda_noise * normal(rng);
  const auto& ga = scene.images[a].gravity_in_camera;
  const auto& gb = scene.images[b].gravity_in_camera;
  Mat3 Ra, Rb;
  pair.used_gravity = ga && gb && AlignmentFromGravity(*ga, &Ra) && AlignmentFromGravity(*gb, &Rb);
  if (pair.used_gravity) m.yaw_rad = YawBetweenAlignments(Ra, Rb, m.R_2_from_1);
  m.UpdateHomographies();
  return pair;
}

AlignmentScene MakeRingScene(const RingSceneOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  AlignmentScene scene;
  const double hfov_focal = (o.width / 2.0) / std::tan(Rad(o.hfov_deg) / 2.0);
  for (int i = 0; i < o.num_views; ++i) {
    const double f = o.focals_px.empty() ? hfov_focal : o.focals_px[i % o.focals_px.size()];
    const double roll = Rad(o.max_roll_deg) * unit(rng), pitch = Rad(o.max_pitch_deg) * unit(rng);
    const Mat3 R = RotationY(Rad(o.yaw_step_deg * i)) * AlignmentFromRollPitch(roll, pitch);
    scene.truth.push_back(camera::MakeCamera(o.width, o.height, f, o.lambda, R));
    alignment::AlignmentImage image;
    image.width = o.width;
    image.height = o.height;
    if (o.gravity) {
      image.gravity_in_camera =
          PerturbDirection(R.transpose() * Vec3(0, 1, 0), o.gravity_noise_deg, rng);
      image.gravity_sigma_deg = std::max(o.gravity_noise_deg, 0.01);
    }
    scene.images.push_back(image);
  }
  for (int i = 0; i < o.num_views; ++i) {
    for (int gap = 1; gap <= o.max_view_gap; ++gap) {
      int j = i + gap;
      if (j >= o.num_views) {
        if (!o.closed || o.num_views <= 2 * gap) continue;  // No wrap, or it would repeat a pair.
        j -= o.num_views;
      }
      const int a = std::min(i, j), b = std::max(i, j);
      const Mat3 R_b_from_a =
          scene.truth[b].R_world_from_camera.transpose() * scene.truth[a].R_world_from_camera;
      alignment::VerifiedPair pair = MakeScenePair(scene, a, b, R_b_from_a, o, rng);
      if (pair.num_inliers > 0) scene.pairs.push_back(std::move(pair));
    }
  }
  return scene;
}

void AppendScene(const AlignmentScene& other, AlignmentScene* scene) {
  const int offset = static_cast<int>(scene->images.size());
  scene->images.insert(scene->images.end(), other.images.begin(), other.images.end());
  scene->truth.insert(scene->truth.end(), other.truth.begin(), other.truth.end());
  for (alignment::VerifiedPair pair : other.pairs) {
    pair.image_a += offset;
    pair.image_b += offset;
    scene->pairs.push_back(std::move(pair));
  }
}

PanoramaErrors EvaluatePanorama(const AlignmentScene& scene,
                                const alignment::AlignedPanorama& panorama, std::mt19937_64& rng) {
  PanoramaErrors e;
  const int n = static_cast<int>(panorama.images.size());
  std::vector<double> down, focal;
  for (int i = 0; i < n; ++i) {
    const camera::Camera& est = panorama.cameras[i];
    const camera::Camera& truth = scene.truth[panorama.images[i]];
    for (int j = i + 1; j < n; ++j) {
      const camera::Camera& est_j = panorama.cameras[j];
      const camera::Camera& truth_j = scene.truth[panorama.images[j]];
      e.max_relative_rotation_deg = std::max(
          e.max_relative_rotation_deg,
          RotationErrorDeg(est.R_world_from_camera.transpose() * est_j.R_world_from_camera,
                           truth.R_world_from_camera.transpose() * truth_j.R_world_from_camera));
    }
    const Vec3 y(0, 1, 0);
    down.push_back(AngleDeg(est.R_world_from_camera.transpose() * y,
                            truth.R_world_from_camera.transpose() * y));
    focal.push_back(std::abs(est.focal_px - truth.focal_px) / truth.focal_px);
    e.max_lambda_abs = std::max(e.max_lambda_abs, std::abs(est.lambda - truth.lambda));
  }
  e.max_down_deg = *std::max_element(down.begin(), down.end());
  e.median_down_deg = Median(down);
  e.max_focal_rel = *std::max_element(focal.begin(), focal.end());
  e.median_focal_rel = Median(focal);

  std::vector<int> local(scene.images.size(), -1);
  for (int i = 0; i < n; ++i) local[panorama.images[i]] = i;
  std::vector<double> transfer;
  for (const alignment::VerifiedPair& pair : scene.pairs) {
    const int a = local[pair.image_a], b = local[pair.image_b];
    if (a < 0 || b < 0) continue;
    const camera::Camera& ta = scene.truth[pair.image_a];
    const camera::Camera& tb = scene.truth[pair.image_b];
    const camera::Camera& ea = panorama.cameras[a];
    const camera::Camera& eb = panorama.cameras[b];
    std::uniform_real_distribution<double> ux(0, ta.width - 1), uy(0, ta.height - 1);
    for (int k = 0, found = 0; k < 2000 && found < 20; ++k) {
      const Vec2 xa = DrawVec2(ux, uy, rng);
      Vec2 xb_true, xb_est;
      const Vec3 world = ta.R_world_from_camera * camera::RayInCameraFromPixel(ta, xa);
      if (!camera::PixelFromRayInCamera(tb, tb.R_world_from_camera.transpose() * world, &xb_true) ||
          !InImage(tb, xb_true))
        continue;
      ++found;
      const Vec3 world_est = ea.R_world_from_camera * camera::RayInCameraFromPixel(ea, xa);
      transfer.push_back(
          camera::PixelFromRayInCamera(eb, eb.R_world_from_camera.transpose() * world_est, &xb_est)
              ? (xb_est - xb_true).norm()
              : 1e9);
    }
  }
  e.median_transfer_px = Median(transfer);
  return e;
}

}  // namespace plumb::testing
