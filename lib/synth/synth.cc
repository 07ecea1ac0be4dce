#include "lib/synth/synth.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <system_error>

#include "lib/compose/projection.h"
#include "lib/io/image.h"
#include "lib/io/sidecar.h"
#include "solvers/gravity.h"

namespace plumb::synth {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = M_PI;
constexpr double kDegToRad = M_PI / 180.0;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Uniform in [0, 1) from the raw 64-bit output: std::uniform_real_distribution is
// implementation-defined, this is the same on every platform.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

// Box-Muller; consumes exactly two draws.
double StandardNormal(std::mt19937_64& rng) {
  const double u1 = 1.0 - Uniform01(rng);  // (0, 1]: log stays finite.
  const double u2 = Uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

// Where one output pixel lands in a W x H panorama: the centre and the axes of its footprint
// ellipse, from the Jacobian d(u, v) / d(x, y) of the pixel-to-panorama map.
struct Footprint {
  Vec2 uv;
  Vec2 major_direction;  // Unit, in panorama pixels.
  Vec2 major_in_view;    // The view-pixel step J maps onto the whole long axis [view px].
  double major = 0.0;    // Length of the long axis [panorama px].
  double minor = 0.0;    // Length of the short axis [panorama px].
};

Footprint ComputeFootprint(const camera::Camera& camera, double x, double y, int pano_width,
                           int pano_height) {
  const Mat3& R = camera.R_world_from_camera;
  const Vec3 d = R * camera::RayInCameraFromPixel(camera, Vec2(x, y));
  // Differences of unit rays half a pixel either side: the directional derivatives per pixel.
  const Vec3 d_dx = R * (camera::RayInCameraFromPixel(camera, Vec2(x + 0.5, y)) -
                         camera::RayInCameraFromPixel(camera, Vec2(x - 0.5, y)));
  const Vec3 d_dy = R * (camera::RayInCameraFromPixel(camera, Vec2(x, y + 0.5)) -
                         camera::RayInCameraFromPixel(camera, Vec2(x, y - 0.5)));
  const double cos_lat = std::max(std::hypot(d.x(), d.z()), 1e-9);
  const double sin_lon = cos_lat > 1e-9 ? d.x() / cos_lat : 0.0;
  const double cos_lon = cos_lat > 1e-9 ? d.z() / cos_lat : 1.0;
  const double sin_lat = -d.y();
  // Unit tangents along increasing longitude and latitude.
  const Vec3 e_lon(cos_lon, 0.0, -sin_lon);
  const Vec3 e_lat(-sin_lat * sin_lon, -cos_lat, -sin_lat * cos_lon);
  const double u_per_rad = pano_width / (2.0 * kPi);
  const double v_per_rad = pano_height / kPi;
  const double j00 = e_lon.dot(d_dx) / cos_lat * u_per_rad,
               j01 = e_lon.dot(d_dy) / cos_lat * u_per_rad;
  const double j10 = -e_lat.dot(d_dx) * v_per_rad, j11 = -e_lat.dot(d_dy) * v_per_rad;
  // Axes of the ellipse J * unit circle: square roots of the eigenvalues of J J^T.
  const double a = j00 * j00 + j01 * j01, b = j00 * j10 + j01 * j11, c = j10 * j10 + j11 * j11;
  const double mean = 0.5 * (a + c);
  const double spread = std::sqrt(0.25 * (a - c) * (a - c) + b * b);
  Footprint fp;
  fp.uv = compose::EquirectFromDirection(d, pano_width, pano_height);
  fp.major = std::sqrt(mean + spread);
  fp.minor = std::sqrt(std::max(mean - spread, 0.0));
  if (std::abs(b) > 1e-12 * (a + c)) {
    fp.major_direction = Vec2(mean + spread - c, b).normalized();
  } else {
    fp.major_direction = a >= c ? Vec2(1, 0) : Vec2(0, 1);
  }
  // J = U diag(major, minor) V^T: the long axis is J v1 with v1 = J^T u1 / major.
  if (fp.major > 0.0) {
    fp.major_in_view = Vec2(j00 * fp.major_direction.x() + j10 * fp.major_direction.y(),
                            j01 * fp.major_direction.x() + j11 * fp.major_direction.y()) /
                       fp.major;
  }
  return fp;
}

// Taps along the long axis, and the footprint each tap must filter [panorama px].
void PlanTaps(const Footprint& fp, int max_anisotropy, int* taps, double* tap_footprint) {
  const double ratio = fp.major / std::max(fp.minor, 1.0);
  *taps = std::clamp(static_cast<int>(std::ceil(ratio - 1e-9)), 1, max_anisotropy);
  *tap_footprint = std::max(fp.major / *taps, fp.minor);
}

// Linear sample of row y of a level (any integer y: rows beyond a pole are the rows before it,
// half a turn round, as on the sphere) at column u, accumulated with weight into sum. Longitude
// wraps.
void AccumulateRow(const cv::Mat& level, double u, int y, double weight, double* sum) {
  const int cn = level.channels();
  const int w = level.cols, h = level.rows;
  if (y < 0 || y >= h) {
    y = std::clamp(y < 0 ? -1 - y : 2 * h - 1 - y, 0, h - 1);
    u += 0.5 * w;
  }
  const double fu = std::floor(u);
  const double au = u - fu;
  int x0 = static_cast<int>(std::fmod(fu, w));
  if (x0 < 0) x0 += w;
  const int x1 = x0 + 1 == w ? 0 : x0 + 1;
  const float* row = level.ptr<float>(y);
  for (int k = 0; k < cn; ++k) {
    sum[k] += weight * ((1 - au) * row[x0 * cn + k] + au * row[x1 * cn + k]);
  }
}

// Bilinear sample of one level at level-0 coordinates (u0, v0), accumulated with weight into sum.
void AccumulateBilinear(const cv::Mat& level, double scale_u, double scale_v, double u0, double v0,
                        double weight, double* sum) {
  const double u = (u0 + 0.5) * scale_u - 0.5;
  const double v = (v0 + 0.5) * scale_v - 0.5;
  const double fv = std::floor(v);
  const double av = v - fv;
  const int y0 = static_cast<int>(fv);
  AccumulateRow(level, u, y0, (1 - av) * weight, sum);
  AccumulateRow(level, u, y0 + 1, av * weight, sum);
}

// Pads an equirectangular image by p pixels as the sphere continues: columns wrap around, and the
// rows beyond a pole are the rows before it, half a turn round.
cv::Mat PadSphere(const cv::Mat& src, int p) {
  const int w = src.cols, h = src.rows;
  cv::Mat padded;
  cv::copyMakeBorder(src, padded, p, p, p, p, cv::BORDER_WRAP);
  const size_t pixel_bytes = src.elemSize();
  for (int k = 0; k < p && k < h; ++k) {
    uchar* top = padded.ptr(p - 1 - k);
    uchar* bottom = padded.ptr(p + h + k);
    const uchar* src_top = src.ptr(k);
    const uchar* src_bottom = src.ptr(h - 1 - k);
    for (int c = -p; c < w + p; ++c) {
      int sc = (c + w / 2) % w;
      if (sc < 0) sc += w;
      std::copy_n(src_top + sc * pixel_bytes, pixel_bytes, top + (c + p) * pixel_bytes);
      std::copy_n(src_bottom + sc * pixel_bytes, pixel_bytes, bottom + (c + p) * pixel_bytes);
    }
  }
  return padded;
}

std::string Format(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string ViewStem(int index, int views) {
  const int digits = std::max(3, static_cast<int>(std::to_string(std::max(views - 1, 0)).size()));
  std::string number = std::to_string(index);
  if (static_cast<int>(number.size()) < digits) number.insert(0, digits - number.size(), '0');
  return "view_" + number;
}

}  // namespace

camera::Camera MakeViewCamera(int width, int height, double fov_deg, double lambda,
                              const Mat3& R_world_from_camera) {
  return camera::MakeCamera(width, height, 0.5 * width / std::tan(0.5 * fov_deg * kDegToRad),
                            lambda, R_world_from_camera);
}

EquirectPyramid BuildEquirectPyramid(const cv::Mat& equirect, int min_width) {
  EquirectPyramid pyramid;
  CV_Assert(equirect.depth() == CV_32F && !equirect.empty());
  pyramid.levels.push_back(equirect);
  // Binomial 5-tap kernel (pyrDown's), then area-halve: the area step keeps pixel centres where
  // the normalised mapping puts them (pyrDown's decimation is half a pixel off).
  const cv::Mat kernel =
      (cv::Mat_<float>(5, 1) << 1 / 16.f, 4 / 16.f, 6 / 16.f, 4 / 16.f, 1 / 16.f);
  constexpr int kPad = 2;
  while (pyramid.levels.back().cols / 2 >= std::max(min_width, 2) &&
         pyramid.levels.back().rows / 2 >= 1) {
    const cv::Mat& last = pyramid.levels.back();
    cv::Mat blurred;
    cv::sepFilter2D(PadSphere(last, kPad), blurred, -1, kernel, kernel, cv::Point(-1, -1), 0,
                    cv::BORDER_REPLICATE);
    cv::Mat next;
    cv::resize(blurred(cv::Rect(kPad, kPad, last.cols, last.rows)), next,
               cv::Size(std::max(1, (last.cols + 1) / 2), std::max(1, (last.rows + 1) / 2)), 0, 0,
               cv::INTER_AREA);
    pyramid.levels.push_back(next);
  }
  return pyramid;
}

std::string RenderOptions::Check() const {
  if (max_anisotropy < 1 || max_anisotropy > 64) {
    return "max_anisotropy must be in [1, 64], got " + std::to_string(max_anisotropy);
  }
  return "";
}

cv::Mat RenderView(const EquirectPyramid& pyramid, const camera::Camera& camera,
                   const RenderOptions& options) {
  CV_Assert(!pyramid.levels.empty() && camera.width > 0 && camera.height > 0);
  const cv::Mat& base = pyramid.levels[0];
  const int cn = base.channels();
  CV_Assert(cn >= 1 && cn <= 4);
  const int num_levels = static_cast<int>(pyramid.levels.size());
  std::vector<double> scale_u(num_levels), scale_v(num_levels);
  for (int l = 0; l < num_levels; ++l) {
    scale_u[l] = static_cast<double>(pyramid.levels[l].cols) / base.cols;
    scale_v[l] = static_cast<double>(pyramid.levels[l].rows) / base.rows;
  }
  cv::Mat view(camera.height, camera.width, CV_MAKETYPE(CV_32F, cn));
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      float* out = view.ptr<float>(y);
      for (int x = 0; x < camera.width; ++x) {
        const Footprint fp = ComputeFootprint(camera, x, y, base.cols, base.rows);
        int taps = 1;
        double tap_footprint = 1.0;
        PlanTaps(fp, options.max_anisotropy, &taps, &tap_footprint);
        // Trilinear: the two levels around log2 of the footprint.
        const double level = std::clamp(std::log2(std::max(tap_footprint, 1.0)), 0.0,
                                        static_cast<double>(num_levels - 1));
        const int l0 = std::min(static_cast<int>(level), num_levels - 1);
        const int l1 = std::min(l0 + 1, num_levels - 1);
        const double t = level - l0;
        double sum[4] = {0, 0, 0, 0};
        for (int k = 0; k < taps; ++k) {
          const double offset = (k + 0.5) / taps - 0.5;
          const Vec2 uv = taps == 1 ? fp.uv
                                    : compose::EquirectFromDirection(
                                          camera.R_world_from_camera *
                                              camera::RayInCameraFromPixel(
                                                  camera, Vec2(x, y) + offset * fp.major_in_view),
                                          base.cols, base.rows);
          AccumulateBilinear(pyramid.levels[l0], scale_u[l0], scale_v[l0], uv.x(), uv.y(),
                             (1.0 - t) / taps, sum);
          if (t > 0.0) {
            AccumulateBilinear(pyramid.levels[l1], scale_u[l1], scale_v[l1], uv.x(), uv.y(),
                               t / taps, sum);
          }
        }
        for (int k = 0; k < cn; ++k) out[x * cn + k] = static_cast<float>(sum[k]);
      }
    }
  });
  return view;
}

double FinestFootprint(const camera::Camera& camera, int pano_width, int pano_height,
                       const RenderOptions& options, int stride) {
  stride = std::max(stride, 1);
  double finest = std::numeric_limits<double>::infinity();
  auto visit = [&](int x, int y) {
    const Footprint fp = ComputeFootprint(camera, x, y, pano_width, pano_height);
    int taps = 1;
    double tap_footprint = 1.0;
    PlanTaps(fp, options.max_anisotropy, &taps, &tap_footprint);
    finest = std::min(finest, tap_footprint);
  };
  // The grid plus the border rows and columns, where a rectilinear view samples most finely.
  for (int y = 0; y < camera.height; y += stride) {
    for (int x = 0; x < camera.width; x += stride) visit(x, y);
    visit(camera.width - 1, y);
  }
  for (int x = 0; x < camera.width; x += stride) visit(x, camera.height - 1);
  visit(camera.width - 1, camera.height - 1);
  return finest;
}

std::string SynthOptions::Check() const {
  auto out_of = [](const char* name, const std::string& range, double value) {
    return std::string(name) + " must be " + range + ", got " + Format(value);
  };
  if (views < 1 || views > 100000) return out_of("views", "in [1, 100000]", views);
  if (!std::isfinite(step_deg)) return out_of("step_deg", "finite", step_deg);
  if (!std::isfinite(yaw0_deg)) return out_of("yaw0_deg", "finite", yaw0_deg);
  if (!(fov_deg > 0.0 && fov_deg <= 170.0)) return out_of("fov_deg", "in (0, 170]", fov_deg);
  if (width < 8 || width > 32768) return out_of("width", "in [8, 32768] px", width);
  if (height < 8 || height > 32768) return out_of("height", "in [8, 32768] px", height);
  if (!(pitch_deg >= 0.0 && pitch_deg <= 90.0)) return out_of("pitch_deg", "in [0, 90]", pitch_deg);
  if (!(std::abs(pitch0_deg) + pitch_deg <= 90.0)) {
    return out_of("pitch0_deg", "with |pitch0| + pitch <= 90", pitch0_deg);
  }
  if (!(roll_deg >= 0.0 && roll_deg <= 180.0)) return out_of("roll_deg", "in [0, 180]", roll_deg);
  if (!std::isfinite(lambda)) return out_of("lambda", "finite", lambda);
  // The division model must stay one-to-one over the whole image: 1 + lambda r^2 > 0 (barrel) and
  // lambda r^2 < 1 (pincushion) at the corners.
  const double s = std::max(width, height) / 2.0;
  const double r2 = (std::pow((width - 1) / 2.0, 2) + std::pow((height - 1) / 2.0, 2)) / (s * s);
  if (lambda < 0.0 && !(1.0 + lambda * r2 > 0.05)) {
    return "lambda " + Format(lambda) + " folds the image corners (barrel division model needs " +
           "1 + lambda r^2 > 0.05 at r^2 = " + Format(r2) + "): use lambda > " + Format(-0.95 / r2);
  }
  if (lambda > 0.0 && !(lambda * r2 < 0.95)) {
    return "lambda " + Format(lambda) + " folds the image corners (pincushion division model " +
           "needs lambda r^2 < 0.95 at r^2 = " + Format(r2) + "): use lambda < " +
           Format(0.95 / r2);
  }
  if (!(gravity_noise_deg >= 0.0 && gravity_noise_deg <= 45.0)) {
    return out_of("gravity_noise_deg", "in [0, 45]", gravity_noise_deg);
  }
  if (extension != "jpg" && extension != "png" && extension != "tif" && extension != "exr") {
    return "extension must be jpg, png, tif or exr, got \"" + extension + "\"";
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    return out_of("jpeg_quality", "in [1, 100]", jpeg_quality);
  }
  if (const std::string problem = render.Check(); !problem.empty()) return "render." + problem;
  return "";
}

std::vector<SynthView> PlanViews(const SynthOptions& options) {
  std::mt19937_64 rng(options.seed);
  std::vector<SynthView> views;
  views.reserve(options.views);
  for (int i = 0; i < options.views; ++i) {
    SynthView view;
    const std::string stem = ViewStem(i, options.views);
    view.image_file = stem + "." + options.extension;
    view.sidecar_file = stem + ".json";
    view.yaw_deg = options.yaw0_deg + i * options.step_deg;
    view.pitch_deg = options.pitch0_deg + Uniform(rng, -options.pitch_deg, options.pitch_deg);
    view.roll_deg = Uniform(rng, -options.roll_deg, options.roll_deg);
    const Mat3 R_align =
        AlignmentFromRollPitch(view.roll_deg * kDegToRad, view.pitch_deg * kDegToRad);
    const Mat3 R_world_from_camera = RotationY(view.yaw_deg * kDegToRad) * R_align;
    view.camera = MakeViewCamera(options.width, options.height, options.fov_deg, options.lambda,
                                 R_world_from_camera);
    view.gravity_true_in_camera = R_world_from_camera.transpose() * Vec3(0, 1, 0);

    // Noise: turn gravity by |N(0, G)| about a random axis perpendicular to it.
    const Vec3& g = view.gravity_true_in_camera;
    const Vec3 t1 = g.unitOrthogonal();
    const Vec3 t2 = g.cross(t1);
    const double azimuth = Uniform(rng, 0.0, 2.0 * kPi);
    const double angle = std::abs(StandardNormal(rng)) * options.gravity_noise_deg * kDegToRad;
    const Vec3 axis = std::cos(azimuth) * t1 + std::sin(azimuth) * t2;
    view.gravity_sidecar_in_camera =
        (std::cos(angle) * g + std::sin(angle) * axis.cross(g)).normalized();
    views.push_back(view);
  }
  return views;
}

namespace {

// Options check, view plan, and the refusal to replace existing outputs: everything Synthesize does
// before touching the panorama. False (with result->failure set) when it must stop.
bool PrepareSynthesis(const fs::path& out_dir, const SynthOptions& options, SynthResult* result) {
  using Failure = SynthResult::Failure;
  if (const std::string problem = options.Check(); !problem.empty()) {
    result->failure = Failure::kBadOptions;
    result->error = problem;
    return false;
  }
  result->views = PlanViews(options);
  if (options.overwrite) return true;
  std::error_code ec;
  std::vector<fs::path> outputs = {out_dir / "ground_truth.json"};
  for (const SynthView& view : result->views) {
    outputs.push_back(out_dir / view.image_file);
    outputs.push_back(out_dir / view.sidecar_file);
  }
  for (const fs::path& output : outputs) {
    if (fs::exists(output, ec)) {
      result->failure = Failure::kOutputExists;
      result->error = output.string() + " already exists (use --force to replace it)";
      return false;
    }
  }
  return true;
}

// The smallest footprint of any planned view's pixel in a pano_width x pano_height panorama.
double FinestFootprintOfViews(const std::vector<SynthView>& views, int pano_width, int pano_height,
                              const RenderOptions& options) {
  double finest = std::numeric_limits<double>::infinity();
  for (const SynthView& view : views) {
    finest = std::min(finest, FinestFootprint(view.camera, pano_width, pano_height, options));
  }
  return finest;
}

// Renders result->views from pyramid and writes them, their sidecars and ground_truth.json.
void WriteSynthesis(const EquirectPyramid& pyramid, const std::string& source_name,
                    const fs::path& out_dir, const SynthOptions& options, SynthResult* result) {
  using Failure = SynthResult::Failure;
  auto fail = [result](Failure failure, std::string message) {
    result->failure = failure;
    result->error = std::move(message);
  };
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir, ec)) {
    return fail(Failure::kWriteFailed,
                out_dir.string() + ": cannot create the output folder (" + ec.message() + ")");
  }
  std::ostringstream generator;
  generator << "plumb synth " << source_name << " --views " << options.views << " --step-deg "
            << options.step_deg << " --yaw0-deg " << options.yaw0_deg << " --fov-deg "
            << options.fov_deg << " --size " << options.width << "x" << options.height
            << " --pitch-deg " << options.pitch_deg << " --pitch0-deg " << options.pitch0_deg
            << " --roll-deg " << options.roll_deg << " --lambda " << options.lambda
            << " --gravity-noise-deg " << options.gravity_noise_deg << " --seed " << options.seed;
  result->truth.source = source_name;
  result->truth.generator = generator.str();

  io::WriteOptions write_options;
  write_options.jpeg_quality = options.jpeg_quality;
  write_options.overwrite = options.overwrite;
  for (const SynthView& view : result->views) {
    const auto render_start = std::chrono::steady_clock::now();
    const cv::Mat pixels = RenderView(pyramid, view.camera, options.render);
    result->render_seconds += Seconds(render_start);

    const auto write_start = std::chrono::steady_clock::now();
    if (io::IoStatus status = io::WriteImage(out_dir / view.image_file, pixels, write_options);
        !status.ok) {
      return fail(Failure::kWriteFailed, status.error);
    }
    io::GravityReading reading;
    reading.gravity_in_camera = view.gravity_sidecar_in_camera;
    reading.sigma_deg = std::max(options.gravity_noise_deg, 1e-3);
    if (io::IoStatus status =
            io::WriteGravitySidecar(out_dir / view.sidecar_file, reading, options.overwrite);
        !status.ok) {
      return fail(Failure::kWriteFailed, status.error);
    }
    result->truth.images.push_back(
        io::GroundTruthImageFromCamera(view.camera, view.image_file, "sidecar"));
    result->write_seconds += Seconds(write_start);
  }
  if (io::IoStatus status =
          io::WriteGroundTruth(out_dir / "ground_truth.json", result->truth, options.overwrite);
      !status.ok) {
    return fail(Failure::kWriteFailed, status.error);
  }
}

}  // namespace

SynthResult Synthesize(const fs::path& panorama_path, const fs::path& out_dir,
                       const SynthOptions& options) {
  using Failure = SynthResult::Failure;
  SynthResult result;
  auto fail = [&result](Failure failure, std::string message) {
    result.failure = failure;
    result.error = std::move(message);
    return result;
  };
  if (!PrepareSynthesis(out_dir, options, &result)) return result;

  const auto load_start = std::chrono::steady_clock::now();
  io::ImageInfo info;
  if (io::IoStatus status = io::ReadImageInfo(panorama_path, &info); !status.ok) {
    return fail(Failure::kBadInput, status.error);
  }
  if (std::abs(static_cast<double>(info.width) / info.height - 2.0) > 0.02) {
    return fail(Failure::kBadInput,
                panorama_path.string() + ": " + std::to_string(info.width) + "x" +
                    std::to_string(info.height) +
                    " is not a full 360x180 equirectangular panorama (width must be 2 x height)");
  }
  result.panorama_width = info.width;
  result.panorama_height = info.height;
  // Load once at the resolution the finest output pixel needs; coarser ones use the pyramid.
  const double finest =
      FinestFootprintOfViews(result.views, info.width, info.height, options.render);
  io::LoadOptions load_options;
  load_options.scale = std::clamp(1.0 / finest, 1e-4, 1.0);
  io::LoadedImage panorama;
  if (io::IoStatus status = io::LoadImage(panorama_path, load_options, &panorama); !status.ok) {
    return fail(Failure::kBadInput, status.error);
  }
  result.panorama_scale = panorama.scale;
  const EquirectPyramid pyramid = BuildEquirectPyramid(panorama.pixels);
  panorama = io::LoadedImage();
  result.load_seconds = Seconds(load_start);

  WriteSynthesis(pyramid, panorama_path.filename().string(), out_dir, options, &result);
  return result;
}

SynthResult Synthesize(const PanoramaSource& source, const fs::path& out_dir,
                       const SynthOptions& options) {
  using Failure = SynthResult::Failure;
  SynthResult result;
  if (!source.render || source.min_height < 1 || source.max_height < source.min_height) {
    result.failure = Failure::kBadOptions;
    result.error = "panorama source " + source.name + " has no renderer or an empty height range";
    return result;
  }
  if (!PrepareSynthesis(out_dir, options, &result)) return result;

  const auto load_start = std::chrono::steady_clock::now();
  // Footprints scale inversely with the panorama size: measure at a reference height, then pick
  // the height at which the finest output pixel covers one panorama pixel.
  constexpr int kReferenceHeight = 1024;
  const double finest =
      FinestFootprintOfViews(result.views, 2 * kReferenceHeight, kReferenceHeight, options.render);
  const double needed = std::ceil(kReferenceHeight / std::max(finest, 1e-6) / 8.0 - 1e-9) * 8.0;
  const int height = static_cast<int>(std::clamp(needed, static_cast<double>(source.min_height),
                                                 static_cast<double>(source.max_height)));
  const cv::Mat panorama = source.render(height);
  if (panorama.empty() || panorama.depth() != CV_32F ||
      (panorama.channels() != 1 && panorama.channels() != 3) || panorama.rows != height ||
      panorama.cols != 2 * height) {
    result.failure = Failure::kBadInput;
    result.error = "panorama source " + source.name + " did not render a CV_32FC1/3 image of " +
                   std::to_string(2 * height) + "x" + std::to_string(height);
    return result;
  }
  result.panorama_width = panorama.cols;
  result.panorama_height = panorama.rows;
  result.panorama_scale = 1.0;
  const EquirectPyramid pyramid = BuildEquirectPyramid(panorama);
  result.load_seconds = Seconds(load_start);

  WriteSynthesis(pyramid, source.name, out_dir, options, &result);
  return result;
}

}  // namespace plumb::synth
