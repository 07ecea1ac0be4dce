// Hugin / PanoTools project (.pto) of registered cameras: opens in Hugin, renders with nona.
//
// Per image an i-line: rectilinear lens (f0), v = horizontal field of view, y/p/r = yaw, pitch,
// roll in degrees with R_world_from_camera = Ry(y) Rx(p) Rz(r) (exactly our world frame: see
// pto.cc), a/b/c = PanoTools' radial polynomial fitted to our division model, d/e = principal
// point shift from the image centre [px]. Control points (c-lines) in full-resolution pixels, the
// same pixel convention as ours ((0, 0) = centre of the top-left pixel).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "lib/alignment/alignment.h"
#include "lib/camera/camera.h"
#include "lib/io/status.h"
#include "solvers/types.h"

namespace plumb::report {

struct PtoImage {
  std::string file;  // Written as given: relative to the .pto's folder, or absolute.
  camera::Camera camera;
};

struct PtoControlPoint {
  int image_a = 0, image_b = 0;                   // Indices into PtoProject::images.
  Vec2 a_px = Vec2::Zero(), b_px = Vec2::Zero();  // Full-resolution pixels.
};

struct PtoProject {
  std::vector<PtoImage> images;
  std::vector<PtoControlPoint> control_points;
  // Output canvas: "equirectangular" | "cylindrical" | "rectilinear" | "stereographic".
  std::string projection = "equirectangular";
  // Canvas size [px]. Both 0 (equirectangular only): hfov_deg wide and 180 degrees high at the
  // largest focal length's resolution.
  int width = 0, height = 0;
  double hfov_deg = 360;  // Horizontal field of view of the canvas [deg].
};

// One camera in PanoTools' i-line variables.
struct PtoLens {
  double hfov_deg = 0;         // v [deg]
  double a = 0, b = 0, c = 0;  // Radial polynomial (d = 1 - a - b - c is implied).
  double d_px = 0, e_px = 0;   // Principal point minus image centre ((w-1)/2, (h-1)/2) [px].
  double max_error_px = 0;     // Largest distance of the polynomial from the division model over
                               // the image [px]; 0 without distortion.
};

struct PtoAngles {
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;  // Hugin's y, p, r.
};

// PanoTools' polynomial maps an ideal (rectilinear) radius to a source radius and fixes the scale
// at half the smaller image side, so v absorbs the focal change that fitting the division model
// needs there (v is 2 atan(w / 2f) exactly when lambda = 0).
PtoLens PtoLensFromCamera(const camera::Camera& camera);

// Inverse of R_world_from_camera = Ry(yaw) Rx(pitch) Rz(roll); yaw and roll in (-180, 180],
// pitch in [-90, 90].
PtoAngles PtoAnglesFromRotation(const Mat3& R_world_from_camera);

// The project of one aligned panorama: files[i] names input image i; control points are the
// inliers of the pairs inside the panorama that the final cameras agree with (transfer error
// below max_error_px both ways, as Hugin's cpclean keeps them), at most max_points_per_pair per
// pair (evenly spread over those). Canvas: the PtoProject defaults.
PtoProject MakePtoProject(const alignment::AlignedPanorama& panorama,
                          const std::vector<std::string>& files,
                          const std::vector<alignment::VerifiedPair>& pairs,
                          int max_points_per_pair = 30, double max_error_px = 4.0);

// The project's text; returns "" and sets *error for a project Hugin could not read (no images,
// a file name with a quote or newline, a bad camera, canvas or control point).
std::string PtoText(const PtoProject& project, std::string* error);

// Writes PtoText through a temporary file renamed onto path; refuses an existing file unless
// overwrite.
io::IoStatus WritePto(const std::filesystem::path& path, const PtoProject& project, bool overwrite);

}  // namespace plumb::report
