// Gravity that lies: finds the images whose gravity (sidecar or metadata) the images overlapping
// them contradict. With both gravities of a pair right, the gravity-constrained model (rotation
// about gravity only) fits the matches as well as a free rotation does; with one of them off by a
// few degrees it keeps only a band of them (2 degrees of tilt move the edge pixels of a 1000 px
// focal by ~35 px, beyond a 3 px threshold), while the free rotation fits them all and says by how
// much the two gravities disagree: the angle between R_2_from_1 g1 and g2. An image most of whose
// pairs disagree is the liar.
//
// The yaw-only fit plumb runs anyway screens the pairs: its final polish frees the rotation, so a
// lie shows as a disagreement there too (or the fit fails); only such pairs get the free fit.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lib/robust/pair_geometry.h"
#include "solvers/types.h"

namespace plumb::pipeline {

struct GravityCheckOptions {
  // A pair is inconsistent when the free fit puts the two gravities further apart than the larger
  // of min_disagreement_deg (sidecars' noise is ~0.1 degree, honest pairs stay below 0.3) [deg]
  // and sigma_factor times their combined accuracy sqrt(sigma1^2 + sigma2^2) (a sidecar that says
  // it is coarse is not called a liar for being coarse) [ratio] ...
  double min_disagreement_deg = 1.0;
  double sigma_factor = 5.0;
  // ... and fits clearly better than gravity allows: its rotation, turned to the nearest one
  // consistent with both gravities (same yaw, focal, distortion), keeps fewer than this fraction
  // of its inliers [ratio].
  double max_inlier_fraction = 0.8;
  // The free fit runs only where the yaw-only fit failed or, after its polish, puts the gravities
  // more than this apart [deg]; other pairs count as consistent.
  double screen_disagreement_deg = 0.5;
  // The free fit looks for a consensus down to this inlier ratio and no further, which bounds its
  // iterations (at 99% confidence, 168 for the 3-point baselines): a weaker pair is no evidence
  // either way, and the view graph does not accept one either (alignment::AlignOptions'
  // inlier_ratio). Pairs that do not overlap then cost little [ratio].
  double min_free_inlier_ratio = 0.3;
  // An image's gravity is distrusted while more than this share of its checked pairs is
  // inconsistent [ratio].
  double min_inconsistent_share = 0.5;

  std::string Check() const;  // Empty when valid.
};

// The angle between the two images' gravity directions once image 1's is turned into image 2 by
// R_2_from_1 [deg]: 0 when the gravities agree with the rotation.
double GravityDisagreementDeg(const Mat3& R_2_from_1, const Vec3& gravity1_in_camera,
                              const Vec3& gravity2_in_camera);

// What one pair with gravity on both images says about them.
struct PairGravityVerdict {
  int image_a = 0, image_b = 0;
  // Evidence either way: the yaw-only fit agreed with gravity, or the free fit succeeded.
  bool checked = false;
  bool inconsistent = false;
  double disagreement_deg = 0;  // Of the free fit, else of the yaw-only fit [deg].
  int free_inliers = 0;         // Of the free fit; 0 when it did not run or failed.
  int constrained_inliers = 0;  // Of the free fit turned consistent with gravity.
  double sigma_deg = 0;         // Combined accuracy of the two gravities [deg].
};

// The rule of GravityCheckOptions on a verdict's numbers (checked, disagreement, inliers, sigma).
bool IsInconsistent(const PairGravityVerdict& verdict, const GravityCheckOptions& options);

struct PairGravityCheck {
  PairGravityVerdict verdict;
  std::optional<robust::PairGeometry> free_fit;  // When it ran (successful or not).
};

// Checks one pair (data.has_gravity) from its yaw-only fit, running the free fit (pair_options
// without gravity) when the yaw-only one looks poor. sigma_a/b: the gravities' accuracies [deg].
PairGravityCheck CheckPairGravity(int image_a, int image_b, const robust::PairData& data,
                                  const robust::PairGeometry& yaw_only,
                                  const robust::PairOptions& pair_options, double sigma_a_deg,
                                  double sigma_b_deg, const GravityCheckOptions& options);

struct DistrustedGravity {
  int image = 0;
  double disagreement_deg = 0;  // Median over its inconsistent pairs [deg].
  int inconsistent_pairs = 0;
  int checked_pairs = 0;
  std::string reason;  // "disagrees with 3 of 3 overlapping images by 3.1 deg".
};

// The images whose gravity the verdicts contradict, ascending by image. Greedily: the image with
// the largest share of inconsistent pairs among its checked ones (ties: more inconsistent pairs),
// while that share exceeds min_inconsistent_share; its pairs then leave the counts of the others
// (its partners are not to blame for them), and the next is chosen. Images tied in both are
// distrusted together: their pairs cannot tell them apart (e.g. two images whose only pair
// disagrees).
std::vector<DistrustedGravity> DistrustedImages(int num_images,
                                                const std::vector<PairGravityVerdict>& verdicts,
                                                const GravityCheckOptions& options);

}  // namespace plumb::pipeline
