#include "lib/report/pto.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "lib/camera/camera.h"
#include "solvers/gravity.h"
#include "tests/support/temp_dir.h"

namespace plumb::report {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = std::numbers::pi;
constexpr double kRad = kPi / 180.0;

class PtoTest : public testing::TempDirTest {};

// ---- An independent reader of the written script ----------------------------------------------

// One script line: its type letter, its variables (letters -> text) and the quoted name.
struct Line {
  char type = 0;
  std::map<std::string, std::string> values;
  std::string name;
};

// Splits "i w4032 h3024 ... n"file"" into variables: the key is the leading letters, the rest the
// value (PanoTools' syntax; Hugin's extra variables have two or three letters).
Line ParseLine(const std::string& text) {
  Line line;
  line.type = text[0];
  std::istringstream in(text.substr(1));
  std::string token;
  while (in >> token) {
    if (token[0] == 'n' && token.size() > 1 && token[1] == '"') {
      const size_t begin = text.find("n\"") + 2;
      line.name = text.substr(begin, text.find('"', begin) - begin);
      break;
    }
    size_t split = 0;
    while (split < token.size() && std::isalpha(static_cast<unsigned char>(token[split]))) {
      ++split;
    }
    line.values[token.substr(0, split)] = token.substr(split);
  }
  return line;
}

double Value(const Line& line, const std::string& key) {
  const auto it = line.values.find(key);
  EXPECT_NE(it, line.values.end()) << "missing " << key;
  if (it == line.values.end()) return NAN;
  size_t used = 0;
  const double value = std::stod(it->second, &used);
  EXPECT_EQ(used, it->second.size()) << key << it->second;
  return value;
}

struct Script {
  std::vector<std::string> text;  // All lines.
  std::vector<Line> p, m, i, v, c;
};

Script ParseScript(const std::string& text) {
  Script script;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    script.text.push_back(line);
    if (line.empty() || line[0] == '#') continue;
    const Line parsed = ParseLine(line);
    switch (parsed.type) {
      case 'p':
        script.p.push_back(parsed);
        break;
      case 'm':
        script.m.push_back(parsed);
        break;
      case 'i':
        script.i.push_back(parsed);
        break;
      case 'v':
        script.v.push_back(parsed);
        break;
      case 'c':
        script.c.push_back(parsed);
        break;
      default:
        ADD_FAILURE() << "unexpected line: " << line;
    }
  }
  return script;
}

// ---- PanoTools' mapping, from libpano13's documented stack -------------------------------------
// Panorama pixel -> source pixel for an equirectangular canvas and a rectilinear (f0) image, as
// libpano13's SetMakeParams builds it and nona runs it: rotate_erect, sphere_tp_erect,
// persp_sphere, rect_sphere_tp, resize, radial, vert, horiz, written out here from those
// definitions (not through the code under test).
struct PanoToolsImage {
  double w, h, v_deg, y_deg, p_deg, r_deg, a, b, c, d, e;
};

struct Canvas {
  double width, height, hfov_deg;
};

// libpano13's SetMatrix(a, 0, c, m, 0) = mx(a) * mz(c) with its own axis matrices.
Mat3 PanoToolsMatrix(double a, double c) {
  Mat3 mx, mz;
  mx << 1, 0, 0, 0, std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a);
  mz << std::cos(c), std::sin(c), 0, -std::sin(c), std::cos(c), 0, 0, 0, 1;
  return mx * mz;
}

bool PanoToolsSourcePixel(const Canvas& canvas, const PanoToolsImage& im, const Vec2& pano_px,
                          Vec2* source_px, double* correction_radius_margin) {
  const double distance = canvas.width / (canvas.hfov_deg * kRad);  // Pixels per radian.
  // Hugin's transformImgCoord: centred coordinates.
  double x = pano_px.x() - (canvas.width / 2.0 - 0.5);
  double y = pano_px.y() - (canvas.height / 2.0 - 0.5);
  // rotate_erect: shift by -yaw, wrapped into [-180, 180] degrees.
  x += -im.y_deg * distance * kPi / 180.0;
  while (x < -distance * kPi) x += 2 * distance * kPi;
  while (x > distance * kPi) x -= 2 * distance * kPi;
  // sphere_tp_erect: equirectangular -> equidistant polar coordinates about +z.
  double phi = x / distance, theta = -y / distance + kPi / 2;
  if (theta < 0) {
    theta = -theta;
    phi += kPi;
  }
  if (theta > kPi) {
    theta = 2 * kPi - theta;
    phi += kPi;
  }
  Vec3 ray(std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi));
  // persp_sphere: (back to the sphere,) multiply by the transposed matrix, (back to polar).
  ray = PanoToolsMatrix(-im.p_deg * kRad, -im.r_deg * kRad).transpose() * ray;
  const double r_xy = std::hypot(ray.x(), ray.y());
  const double angle = std::atan2(r_xy, ray.z());
  if (angle >= kPi / 2) return false;  // rect_sphere_tp: behind the image plane.
  // rect_sphere_tp then resize: rectilinear at f' = w / (2 tan(v/2)).
  const double f = im.w / (2.0 * std::tan(im.v_deg * kRad / 2.0));
  Vec2 p = r_xy > 0 ? Vec2(ray.x(), ray.y()) / r_xy * std::tan(angle) * f : Vec2(0, 0);
  // radial (polynomial in r normalised by half the smaller side), then the shifts.
  const double radius = std::min(im.w, im.h) / 2.0;
  const double d = 1.0 - im.a - im.b - im.c;
  const double r = p.norm() / radius;
  *correction_radius_margin = 1e9;
  if (im.a != 0 || im.b != 0 || im.c != 0) {
    // libpano13 stops at the first zero of the slope of r * poly(r) (4a r^3 + 3b r^2 + 2c r + d);
    // it must lie beyond this point.
    double first_zero = 1000;
    for (double t = 0; t < std::min(first_zero, 20.0); t += 1e-3) {
      if (((4 * im.a * t + 3 * im.b) * t + 2 * im.c) * t + d <= 0) first_zero = t;
    }
    *correction_radius_margin = first_zero - r;
  }
  p *= ((im.a * r + im.b) * r + im.c) * r + d;
  p += Vec2(im.d, im.e);
  *source_px = p + Vec2(im.w / 2.0 - 0.5, im.h / 2.0 - 0.5);
  return true;
}

// Equirectangular canvas pixel of a world ray (Hugin's layout: longitude 0 at the centre column,
// latitude down positive below the centre row).
Vec2 CanvasPixel(const Canvas& canvas, const Vec3& ray_in_world) {
  const double distance = canvas.width / (canvas.hfov_deg * kRad);
  const Vec3 u = ray_in_world.normalized();
  return Vec2(canvas.width / 2.0 - 0.5 + distance * std::atan2(u.x(), u.z()),
              canvas.height / 2.0 - 0.5 + distance * std::asin(u.y()));
}

camera::Camera TestCamera(int w, int h, double f, double lambda, double yaw_deg, double pitch_deg,
                          double roll_deg) {
  return camera::MakeCamera(
      w, h, f, lambda,
      RotationY(yaw_deg * kRad) * AlignmentFromRollPitch(roll_deg * kRad, pitch_deg * kRad));
}

std::vector<PtoImage> TestImages() {
  std::vector<PtoImage> images = {
      {"level.jpg", TestCamera(1024, 768, 610, 0.0, 0, 0, 0)},
      {"turned.jpg", TestCamera(1024, 768, 700, 0.0, 30, 20, -15)},
      {"phone.jpg", TestCamera(4032, 3024, 3100, -0.05, -120, -35, 5)},
      {"portrait.jpg", TestCamera(3000, 4000, 2500, -0.1, 170, 60, 90)},
      {"pincushion.jpg", TestCamera(1024, 768, 610, 0.05, -179, -80, 178)},
      {"wide.jpg", TestCamera(1024, 768, 610, -0.15, 95, 10, -40)},
  };
  images[1].camera.principal_point += Vec2(8.25, -3.75);  // Off-centre: Hugin's d/e.
  images[5].camera.principal_point += Vec2(-5.5, 6.0);
  return images;
}

// ---- Tests
// ----------------------------------------------------------------------------------------

TEST(PtoAngles, InvertTheConventionsRotation) {
  for (const auto [yaw, pitch, roll] :
       {std::array{0.0, 0.0, 0.0}, std::array{30.0, 20.0, -15.0}, std::array{-179.5, -89.0, 179.0},
        std::array{120.0, 45.0, 90.0}}) {
    const Mat3 R = RotationY(yaw * kRad) * AlignmentFromRollPitch(roll * kRad, pitch * kRad);
    const PtoAngles angles = PtoAnglesFromRotation(R);
    EXPECT_NEAR(angles.yaw_deg, yaw, 1e-9);
    EXPECT_NEAR(angles.pitch_deg, pitch, 1e-9);
    EXPECT_NEAR(angles.roll_deg, roll, 1e-9);
  }
  // Straight up: yaw and roll turn about one axis; the pair still gives the rotation back.
  const Mat3 up = RotationY(0.3) * AlignmentFromRollPitch(0.2, kPi / 2);
  const PtoAngles angles = PtoAnglesFromRotation(up);
  EXPECT_NEAR(angles.pitch_deg, 90, 1e-6);
  const Mat3 back = RotationY(angles.yaw_deg * kRad) *
                    AlignmentFromRollPitch(angles.roll_deg * kRad, angles.pitch_deg * kRad);
  EXPECT_LT((back - up).norm(), 1e-9);
}

TEST(PtoLens, UndistortedCameraIsExact) {
  camera::Camera camera = TestCamera(1024, 768, 610, 0.0, 0, 0, 0);
  camera.principal_point += Vec2(2.5, -1.0);
  const PtoLens lens = PtoLensFromCamera(camera);
  EXPECT_DOUBLE_EQ(lens.hfov_deg, 2 * std::atan(1024 / (2 * 610.0)) / kRad);
  EXPECT_EQ(lens.a, 0);
  EXPECT_EQ(lens.b, 0);
  EXPECT_EQ(lens.c, 0);
  EXPECT_EQ(lens.max_error_px, 0);
  EXPECT_DOUBLE_EQ(lens.d_px, 2.5);
  EXPECT_DOUBLE_EQ(lens.e_px, -1.0);
}

TEST(PtoLens, FitOfTheDivisionModelIsClose) {
  // Measured maxima of the cubic's misfit over the image (the polynomial cannot be exact).
  struct Case {
    camera::Camera camera;
    double max_error_px;
  } cases[] = {{TestCamera(4032, 3024, 3100, -0.05, 0, 0, 0), 0.05},
               {TestCamera(1024, 768, 610, -0.15, 0, 0, 0), 0.5},
               {TestCamera(1024, 768, 610, 0.05, 0, 0, 0), 0.1},
               {TestCamera(3000, 4000, 2500, -0.1, 0, 0, 0), 0.4}};
  for (const Case& c : cases) {
    const PtoLens lens = PtoLensFromCamera(c.camera);
    EXPECT_GT(lens.max_error_px, 0);
    EXPECT_LT(lens.max_error_px, c.max_error_px) << c.camera.width << " " << c.camera.lambda;
    EXPECT_NE(lens.b, 0);  // The leading term of the division model, r^3.
    EXPECT_EQ(lens.b < 0, c.camera.lambda < 0);
  }
}

TEST_F(PtoTest, PixelsAgreeWithPanoToolsMapping) {
  PtoProject project;
  project.images = TestImages();
  project.width = 8000;
  project.height = 4000;
  const fs::path path = dir_ / "project.pto";
  const io::IoStatus status = WritePto(path, project, false);
  ASSERT_TRUE(status.ok) << status.error;
  const Script script = ParseScript(testing::ReadTextFile(path));
  ASSERT_EQ(script.p.size(), 1u);
  ASSERT_EQ(script.i.size(), project.images.size());
  const Canvas canvas{Value(script.p[0], "w"), Value(script.p[0], "h"), Value(script.p[0], "v")};
  EXPECT_EQ(Value(script.p[0], "f"), 2);

  for (size_t k = 0; k < project.images.size(); ++k) {
    const camera::Camera& camera = project.images[k].camera;
    const Line& line = script.i[k];
    EXPECT_EQ(line.name, project.images[k].file);
    EXPECT_EQ(Value(line, "f"), 0);  // Rectilinear.
    const PanoToolsImage im{Value(line, "w"), Value(line, "h"), Value(line, "v"), Value(line, "y"),
                            Value(line, "p"), Value(line, "r"), Value(line, "a"), Value(line, "b"),
                            Value(line, "c"), Value(line, "d"), Value(line, "e")};
    // The bound: exact without distortion, else the fit's own reported misfit.
    const double tolerance = 0.01 + PtoLensFromCamera(camera).max_error_px;
    double worst = 0;
    for (int gy = 0; gy <= 12; ++gy) {
      for (int gx = 0; gx <= 16; ++gx) {
        const Vec2 pixel((camera.width - 1) * gx / 16.0, (camera.height - 1) * gy / 12.0);
        const Vec3 ray = camera.R_world_from_camera * camera::RayInCameraFromPixel(camera, pixel);
        Vec2 source;
        double margin = 0;
        ASSERT_TRUE(PanoToolsSourcePixel(canvas, im, CanvasPixel(canvas, ray), &source, &margin));
        EXPECT_GT(margin, 0) << "beyond PanoTools' correction radius";
        worst = std::max(worst, (source - pixel).norm());
      }
    }
    EXPECT_LT(worst, tolerance) << project.images[k].file;
    if (camera.lambda == 0) {
      EXPECT_LT(worst, 1e-6) << project.images[k].file;
    }
    std::cout << project.images[k].file << ": worst " << worst << " px (bound " << tolerance
              << ")\n";
  }
}

TEST_F(PtoTest, EveryLineParsesAndCountsAreRight) {
  PtoProject project;
  project.images = TestImages();
  project.width = 6000;
  project.height = 3000;
  project.control_points = {{0, 1, Vec2(10.5, 20.25), Vec2(300, 400)},
                            {1, 2, Vec2(1023, 0), Vec2(0.125, 3023)},
                            {4, 5, Vec2(1.0 / 3.0, 2.0 / 3.0), Vec2(5, 6)}};
  const fs::path path = dir_ / "project.pto";
  ASSERT_TRUE(WritePto(path, project, false).ok);
  const std::string text = testing::ReadTextFile(path);
  const Script script = ParseScript(text);
  EXPECT_EQ(script.text[0], "# hugin project file");
  ASSERT_EQ(script.p.size(), 1u);
  ASSERT_EQ(script.m.size(), 1u);
  ASSERT_EQ(script.i.size(), project.images.size());
  ASSERT_EQ(script.c.size(), project.control_points.size());
  EXPECT_EQ(Value(script.p[0], "w"), 6000);
  EXPECT_EQ(Value(script.p[0], "h"), 3000);
  EXPECT_EQ(Value(script.p[0], "v"), 360);
  EXPECT_FALSE(script.p[0].name.empty());  // Output format.
  for (const Line& line : script.i) {
    for (const auto& [key, value] : line.values) {
      Value(line, key);                                         // All numbers,
      EXPECT_EQ(value.find_first_of("eE"), std::string::npos);  // without exponents.
    }
    for (const char* key : {"w", "h", "f", "v", "y", "p", "r", "a", "b", "c", "d", "e"}) {
      EXPECT_TRUE(line.values.count(key)) << key;
    }
  }
  // The first image fixes the frame; the others' orientations are free; a closing "v".
  ASSERT_EQ(script.v.size(), 3 * (project.images.size() - 1) + 1);
  EXPECT_TRUE(script.v.back().values.empty());
  std::set<std::string> variables;
  for (const Line& line : script.v) {
    for (const auto& [key, value] : line.values) variables.insert(key + value);
  }
  EXPECT_EQ(variables.size(), 3 * (project.images.size() - 1));
  EXPECT_TRUE(variables.count("y1") && variables.count("p5") && variables.count("r3"));
  EXPECT_FALSE(variables.count("y0"));
  for (size_t k = 0; k < project.control_points.size(); ++k) {
    const PtoControlPoint& point = project.control_points[k];
    const Line& line = script.c[k];
    EXPECT_EQ(Value(line, "n"), point.image_a);
    EXPECT_EQ(Value(line, "N"), point.image_b);
    EXPECT_EQ(Value(line, "x"), point.a_px.x());  // Exact: shortest round-trip text.
    EXPECT_EQ(Value(line, "y"), point.a_px.y());
    EXPECT_EQ(Value(line, "X"), point.b_px.x());
    EXPECT_EQ(Value(line, "Y"), point.b_px.y());
    EXPECT_EQ(Value(line, "t"), 0);
  }

  // Projections and their codes.
  for (const auto& [name, code] :
       {std::pair{"rectilinear", 0}, std::pair{"cylindrical", 1}, std::pair{"stereographic", 4}}) {
    project.projection = name;
    project.hfov_deg = 120;
    std::string error;
    const Script other = ParseScript(PtoText(project, &error));
    ASSERT_EQ(other.p.size(), 1u) << error;
    EXPECT_EQ(Value(other.p[0], "f"), code);
    EXPECT_EQ(Value(other.p[0], "v"), 120);
  }
}

TEST_F(PtoTest, DefaultCanvasAndRefusals) {
  PtoProject project;
  project.images = TestImages();
  std::string error;
  const Script script = ParseScript(PtoText(project, &error));
  ASSERT_EQ(script.p.size(), 1u) << error;
  EXPECT_EQ(Value(script.p[0], "w"), std::lround(2 * kPi * 3100));  // Largest focal.
  EXPECT_EQ(Value(script.p[0], "h"), std::lround(kPi * 3100));

  const std::vector<std::pair<std::function<void(PtoProject&)>, std::string>> cases = {
      {[](PtoProject& p) { p.images.clear(); }, "no images"},
      {[](PtoProject& p) { p.projection = "mercator"; }, "unknown projection"},
      {[](PtoProject& p) { p.projection = "rectilinear"; }, "out of range"},
      {[](PtoProject& p) { p.projection = "cylindrical"; }, "canvas size"},
      {[](PtoProject& p) { p.width = 100; }, "canvas size"},
      {[](PtoProject& p) { p.images[2].file = "say \"cheese\".jpg"; }, "image 2"},
      {[](PtoProject& p) { p.images[1].camera.focal_px = 0; }, "image 1"},
      {[](PtoProject& p) { p.images[3].camera.R_world_from_camera(0, 0) = 2; }, "not a rotation"},
      {[](PtoProject& p) {
         p.control_points = {{0, 6, Vec2(1, 1), Vec2(2, 2)}};
       },
       "control point 0"},
      {[](PtoProject& p) {
         p.control_points = {{1, 1, Vec2(1, 1), Vec2(2, 2)}};
       },
       "control point 0"},
  };
  const fs::path path = dir_ / "bad.pto";
  for (const auto& [mutate, expected] : cases) {
    PtoProject bad = project;
    mutate(bad);
    const io::IoStatus status = WritePto(path, bad, false);
    EXPECT_FALSE(status.ok) << expected;
    EXPECT_NE(status.error.find(path.string()), std::string::npos) << status.error;
    EXPECT_NE(status.error.find(expected), std::string::npos)
        << "gave: " << status.error << "\nexpected: " << expected;
    EXPECT_FALSE(fs::exists(path));
  }
  EXPECT_TRUE(fs::is_empty(dir_));  // No temporaries either.

  // Overwriting only when asked.
  ASSERT_TRUE(WritePto(path, project, false).ok);
  const std::string before = testing::ReadTextFile(path);
  PtoProject other = project;
  other.images.pop_back();
  EXPECT_FALSE(WritePto(path, other, false).ok);
  EXPECT_EQ(testing::ReadTextFile(path), before);
  ASSERT_TRUE(WritePto(path, other, true).ok);
  EXPECT_EQ(ParseScript(testing::ReadTextFile(path)).i.size(), other.images.size());
  EXPECT_FALSE(WritePto(dir_ / "no_such_folder" / "x.pto", project, false).ok);
}

// Matches of pixels of a in b through the two cameras (those landing inside b); every fifth one
// of b moved by `shift` px (an outlier when shift is large).
void AddTrueMatches(const camera::Camera& a, const camera::Camera& b, double shift,
                    alignment::VerifiedPair* pair) {
  int k = 0;
  for (double y = 20; y < a.height; y += 60) {
    for (double x = 20; x < a.width; x += 60) {
      const Vec3 ray_in_b = b.R_world_from_camera.transpose() * a.R_world_from_camera *
                            camera::RayInCameraFromPixel(a, Vec2(x, y));
      Vec2 xb;
      if (!camera::PixelFromRayInCamera(b, ray_in_b, &xb) || xb.x() < 0 || xb.y() < 0 ||
          xb.x() > b.width - 1 || xb.y() > b.height - 1) {
        continue;
      }
      pair->inliers_a_px.push_back(Vec2(x, y));
      pair->inliers_b_px.push_back(xb + (k++ % 5 == 4 ? Vec2(shift, 0) : Vec2::Zero()));
    }
  }
}

TEST(MakePtoProject, KeepsThePanoramasImagesAndTheControlPointsItsCamerasAgreeWith) {
  std::vector<std::string> files;
  for (const PtoImage& image : TestImages()) files.push_back(image.file);
  alignment::AlignedPanorama panorama;
  panorama.images = {1, 3, 4};  // Input images 0, 2 and 5 are elsewhere.
  for (double yaw : {0.0, 25.0, 50.0}) {
    panorama.cameras.push_back(TestCamera(1024, 768, 610, -0.1, yaw, 5, -3));
  }
  const camera::Camera& c1 = panorama.cameras[0];
  const camera::Camera& c3 = panorama.cameras[1];
  const camera::Camera& c4 = panorama.cameras[2];
  std::vector<alignment::VerifiedPair> pairs(3);
  pairs[0].image_a = 1;  // Inside, many matches: the cap applies; outliers 10 px off.
  pairs[0].image_b = 3;
  AddTrueMatches(c1, c3, 10.0, &pairs[0]);
  pairs[1].image_a = 0;  // Half outside.
  pairs[1].image_b = 3;
  pairs[1].inliers_a_px = pairs[1].inliers_b_px = {Vec2(1, 1)};
  pairs[2].image_a = 3;  // Inside; 3 px off is within the 4 px the cameras allow.
  pairs[2].image_b = 4;
  AddTrueMatches(c3, c4, 3.0, &pairs[2]);
  ASSERT_GT(pairs[0].inliers_a_px.size(), 50u);

  const PtoProject project = MakePtoProject(panorama, files, pairs, 30);
  ASSERT_EQ(project.images.size(), 3u);
  EXPECT_EQ(project.images[0].file, "turned.jpg");
  EXPECT_EQ(project.images[2].file, "pincushion.jpg");
  EXPECT_EQ(project.images[1].camera.focal_px, c3.focal_px);
  ASSERT_EQ(project.control_points.size(), 60u);
  for (size_t k = 0; k < project.control_points.size(); ++k) {
    const PtoControlPoint& point = project.control_points[k];
    EXPECT_EQ(point.image_a, k < 30 ? 0 : 1);
    EXPECT_EQ(point.image_b, k < 30 ? 1 : 2);
    const camera::Camera& a = project.images[point.image_a].camera;
    const camera::Camera& b = project.images[point.image_b].camera;
    Vec2 xb;
    ASSERT_TRUE(
        camera::PixelFromRayInCamera(b,
                                     b.R_world_from_camera.transpose() * a.R_world_from_camera *
                                         camera::RayInCameraFromPixel(a, point.a_px),
                                     &xb));
    EXPECT_LT((xb - point.b_px).norm(), k < 30 ? 1e-6 : 3.0 + 1e-6) << k;
  }
  // The spread reaches both ends of the agreed matches.
  EXPECT_EQ(project.control_points[0].a_px, pairs[0].inliers_a_px[0]);

  // With a tighter bound the shifted matches of the second pair go as well.
  const PtoProject tight = MakePtoProject(panorama, files, pairs, 1000, 1.0);
  const size_t n0 = pairs[0].inliers_a_px.size(), n2 = pairs[2].inliers_a_px.size();
  EXPECT_EQ(tight.control_points.size(), (n0 - n0 / 5) + (n2 - n2 / 5));
}

}  // namespace
}  // namespace plumb::report
