// Gravity and focal length from an image's own metadata (issue #6), for images without a sidecar.
//
// Gravity sources, first found wins (../shared/data/README.md has a sample of each):
//   "xmp:drone-dji"         drone-dji:GimbalRollDegree/GimbalPitchDegree (absolute gimbal attitude:
//                           pitch -90 = nadir, roll > 0 = right side down: the CONVENTIONS form)
//   "xmp:drone-dji-flight"  drone-dji:FlightRollDegree/FlightPitchDegree when no gimbal angles (a
//                           camera fixed along the aircraft's forward axis)
//   "xmp:pix4d"             senseFly/Pix4D Camera:Roll/Pitch (Pix4D's yaw-pitch-roll: pitch 0 =
//                           nadir with the image top toward the aircraft's nose, 90 = forward)
//   "xmp:gpano"             GPano:PoseRollDegrees/PosePitchDegrees (pitch above the horizon; the
//                           horizon turns counter-clockwise with roll: the CONVENTIONS form)
//   "makernote:apple"       Apple maker note AccelerationVector (rear camera; see below)
//   "makernote:ricoh-theta" Ricoh maker note, THETA subdirectory, tag 3 "roll pitch" in degrees
//                           (R_world_from_camera = Rx(pitch) Rz(roll) of the equirectangular frame)
// Every source describes the camera as it captured, i.e. the frame of the pixels as stored in the
// file, before EXIF orientation: the result is gravity_in_stored_camera, and the caller rotates it
// with OrientationDisplayFromStored(sensor_orientation) (lib/io/image.h).
//
// OpenImageIO gives EXIF and most XMP as attributes, but no maker note (Apple, Ricoh), and it skips
// XMP written as a self-closing <rdf:Description .../> (the GPano sample). Those are read here from
// the file's own bytes: JPEG APP1 segments and the Exif item of HEIF files; TIFF files only through
// OIIO. Exiv2 0.27 (Debian bookworm) decodes neither maker note either, so it would not help.
// Malformed metadata never fails the read: the value is skipped and `notes` says why.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "lib/io/image.h"
#include "lib/io/status.h"
#include "solvers/types.h"

namespace plumb::io {

// Accuracy assumed for metadata gravity [deg]: consumer IMUs at rest, Ricoh's whole degrees.
constexpr double kMetadataGravitySigmaDeg = 1.0;

struct ImageMetadata {
  // EXIF orientation (1..8) relating the stored frame of the gravity to the displayed image. For
  // JPEG/TIFF it equals the pixel orientation (ImageInfo::orientation); for HEIF the decoder has
  // already turned the pixels, so that is 1 while this is the EXIF value.
  int sensor_orientation = 1;
  std::optional<Vec3> gravity_in_stored_camera;  // Unit length, the direction things fall.
  double gravity_sigma_deg = kMetadataGravitySigmaDeg;
  std::string gravity_source;  // One of the names above; empty without gravity.

  std::optional<double> focal_mm;    // Exif:FocalLength [mm].
  std::optional<double> focal_35mm;  // Exif:FocalLengthIn35mmFilm [mm].
  // Exif:FocalPlaneXResolution as pixels per mm of the file's pixels (rescaled from the capture
  // size Exif:PixelXDimension when the file was resized).
  std::optional<double> focal_plane_px_per_mm;
  std::optional<double> focal_px;  // From focal_35mm, else focal_mm * focal_plane_px_per_mm [px].
  std::string focal_source;        // "exif:35mm", "exif:focal-plane"; empty without focal_px.

  std::vector<std::string> notes;  // Metadata found but not used, and why.
};

struct MetadataOptions {
  // An EXIF focal is kept only when the field of view across max(width, height) lies in
  // [min_fov_deg, max_fov_deg]: wider is a fisheye or a 360 camera (no pinhole), narrower is a
  // resized file whose focal-plane resolution was not updated.
  double min_fov_deg = 2.0;    // [deg]
  double max_fov_deg = 120.0;  // [deg]

  std::string Check() const;  // Empty when valid.
};

// Reads the metadata of one image. Fails only when the file cannot be opened as an image.
IoStatus ReadImageMetadata(const std::filesystem::path& path, const MetadataOptions& options,
                           ImageMetadata* metadata);
// The same from an image already open (its header; maker notes from the file's bytes), which
// stays open for its pixels.
IoStatus ReadImageMetadata(const OpenedImage& image, const MetadataOptions& options,
                           ImageMetadata* metadata);

// The same from a file's bytes in memory (what ReadImageMetadata reads from the file) and OIIO's
// header of it: its attributes (XMP, EXIF focal, orientation) and size. format is OIIO's format
// name; "jpeg" (APP1 segments) and "heif" (the Exif item) have their bytes searched for maker notes
// and XMP, other formats rely on the attributes alone. A spec without attributes leaves only what
// the bytes hold. Fails only for invalid options.
IoStatus ParseImageMetadata(std::string_view file_bytes, const std::string& format,
                            const OIIO::ImageSpec& spec, const MetadataOptions& options,
                            ImageMetadata* metadata);

// The CONVENTIONS roll/pitch form: gravity = (Rx(pitch) Rz(roll))^T [0, 1, 0].
Vec3 GravityFromRollPitchDeg(double roll_deg, double pitch_deg);

// Pix4D's angles of a camera looking down: R_ned_from_body = Rz(yaw) Ry(pitch) Rx(roll) with body
// x = image top, y = image right, z = viewing direction. Gravity = [sin r cos p, sin p, cos r cos
// p].
Vec3 GravityFromPix4dDeg(double roll_deg, double pitch_deg);

// Apple's AccelerationVector [g] in its device axes (+x toward the phone's left, +y toward its
// bottom, +z out of the back, reading up at rest) to gravity in the rear camera's stored frame (the
// phone in landscape with its top to the left: image x = device bottom, y = device left). Returns
// the unit vector -(a_y, a_x, a_z); std::nullopt for a zero or non-finite vector.
std::optional<Vec3> GravityFromAppleAcceleration(const Vec3& acceleration_g);

// Focal in pixels of a w x h image from a 35 mm equivalent focal length (by the diagonal).
double FocalPxFrom35mm(double focal_35mm, int width, int height);

}  // namespace plumb::io
