#include "lib/synth/procedural.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <random>
#include <vector>

#include "lib/compose/projection.h"

namespace plumb::synth {

namespace {

constexpr double kPi = M_PI;
constexpr double kDeg = M_PI / 180.0;
constexpr float kCameraHeight = 1.7f;  // Above the ground plane [m].
constexpr float kHillDistance = 1500;  // Where the ground meets the hills [m].
constexpr float kHazeDistance = 900;   // Ground and facades fade to the horizon colour [m].

// ---- Scene layout random numbers: from the raw 64-bit output, the same on every platform.

class SceneRandom {
 public:
  explicit SceneRandom(std::uint64_t seed) : rng_(seed) {}
  double Uniform01() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  float Uniform(double lo, double hi) { return static_cast<float>(lo + (hi - lo) * Uniform01()); }
  bool Chance(double p) { return Uniform01() < p; }
  int Index(int n) { return std::min(n - 1, static_cast<int>(Uniform01() * n)); }
  std::uint32_t Bits() { return static_cast<std::uint32_t>(rng_() >> 32); }

 private:
  std::mt19937_64 rng_;
};

// ---- Hash-based value noise.

// A 32-bit integer hash (the "lowbias32" finaliser).
inline std::uint32_t HashMix(std::uint32_t h) {
  h ^= h >> 16;
  h *= 0x7feb352dU;
  h ^= h >> 15;
  h *= 0x846ca68bU;
  h ^= h >> 16;
  return h;
}

inline std::uint32_t Hash2(int x, int y, std::uint32_t seed) {
  return HashMix(static_cast<std::uint32_t>(x) + HashMix(static_cast<std::uint32_t>(y) + seed));
}

inline float ToUnit(std::uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

// floor() for |x| < 2^31 without a libm call (plain x86-64 has no rounding instruction).
inline int FloorInt(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i));
}
inline float Floor(float x) { return static_cast<float>(FloorInt(x)); }

inline float Fade(float t) { return t * t * t * (t * (t * 6.0f - 15.0f) + 10.0f); }
inline float Lerp(float a, float b, float t) { return a + (b - a) * t; }
inline float Clamp01(float x) { return std::clamp(x, 0.0f, 1.0f); }
inline float SmoothStep(float lo, float hi, float x) {
  const float t = Clamp01((x - lo) / (hi - lo));
  return t * t * (3.0f - 2.0f * t);
}

// Value noise in [0, 1]: hashed values at integer lattice points, quintic interpolation.
// Lattice points are hashed as HashMix(x Px + y Py + z Pz + seed): large odd multipliers spread
// neighbouring points apart, the finaliser mixes them.
constexpr std::uint32_t kPx = 0x8da6b343U, kPy = 0xd8163841U, kPz = 0xcb1ab31fU;

float ValueNoise2(float x, float y, std::uint32_t seed) {
  const float fx = Floor(x), fy = Floor(y);
  const std::uint32_t hx = static_cast<std::uint32_t>(static_cast<int>(fx)) * kPx;
  const std::uint32_t hy = static_cast<std::uint32_t>(static_cast<int>(fy)) * kPy + seed;
  const float sx = Fade(x - fx), sy = Fade(y - fy);
  const auto at = [](std::uint32_t h) { return ToUnit(HashMix(h)); };
  return Lerp(Lerp(at(hx + hy), at(hx + kPx + hy), sx),
              Lerp(at(hx + hy + kPy), at(hx + kPx + hy + kPy), sx), sy);
}

float ValueNoise3(float x, float y, float z, std::uint32_t seed) {
  const float fx = Floor(x), fy = Floor(y), fz = Floor(z);
  const std::uint32_t hx = static_cast<std::uint32_t>(static_cast<int>(fx)) * kPx;
  const std::uint32_t hy = static_cast<std::uint32_t>(static_cast<int>(fy)) * kPy;
  const std::uint32_t hz = static_cast<std::uint32_t>(static_cast<int>(fz)) * kPz + seed;
  const float sx = Fade(x - fx), sy = Fade(y - fy), sz = Fade(z - fz);
  const auto at = [](std::uint32_t h) { return ToUnit(HashMix(h)); };
  float plane[2];
  for (int dz = 0; dz < 2; ++dz) {
    const std::uint32_t hyz0 = hy + hz + dz * kPz, hyz1 = hyz0 + kPy;
    plane[dz] = Lerp(Lerp(at(hx + hyz0), at(hx + kPx + hyz0), sx),
                     Lerp(at(hx + hyz1), at(hx + kPx + hyz1), sx), sy);
  }
  return Lerp(plane[0], plane[1], sz);
}

// Filtered fractal sums in [0, 1]: octave k has frequency 2^k (per unit of the coordinates) and
// amplitude gain^k. `footprint` is one pixel's size in the same units; an octave whose cell is
// below two footprints fades to its mean (0.5) and is gone at one footprint.
inline float OctaveFade(float frequency, float footprint) {
  return Clamp01(1.0f / (frequency * footprint) - 1.0f);
}

float Fbm2(float x, float y, std::uint32_t seed, int octaves, float footprint, float gain = 0.5f) {
  float sum = 0, norm = 0, amplitude = 1, frequency = 1;
  for (int k = 0; k < octaves; ++k) {
    const float fade = OctaveFade(frequency, footprint);
    float value = 0.5f;
    if (fade > 0.0f) {
      value = Lerp(
          0.5f,
          ValueNoise2(x * frequency + 0.37f * k, y * frequency + 0.61f * k, seed + 0x9e3779b9U * k),
          fade);
    }
    sum += amplitude * value;
    norm += amplitude;
    amplitude *= gain;
    frequency *= 2.0f;
  }
  return sum / norm;
}

float Fbm3(float x, float y, float z, std::uint32_t seed, int octaves, float footprint,
           float gain = 0.5f) {
  float sum = 0, norm = 0, amplitude = 1, frequency = 1;
  for (int k = 0; k < octaves; ++k) {
    const float fade = OctaveFade(frequency, footprint);
    float value = 0.5f;
    if (fade > 0.0f) {
      value = Lerp(0.5f,
                   ValueNoise3(x * frequency + 0.37f * k, y * frequency + 0.61f * k,
                               z * frequency + 0.23f * k, seed + 0x9e3779b9U * k),
                   fade);
    }
    sum += amplitude * value;
    norm += amplitude;
    amplitude *= gain;
    frequency *= 2.0f;
  }
  return sum / norm;
}

// The fBm of Fbm3 for a caller that only needs its exact value inside [lo, hi]: returns as soon as
// the octaves still to come cannot bring the sum into that band (with a value on the same side).
float Fbm3Band(float x, float y, float z, std::uint32_t seed, int octaves, float footprint,
               float gain, float lo, float hi) {
  float norm = 0;
  for (float k = 0, amplitude = 1; k < octaves; ++k, amplitude *= gain) norm += amplitude;
  float sum = 0, amplitude = 1, frequency = 1, remaining = norm;
  for (int k = 0; k < octaves; ++k) {
    const float fade = OctaveFade(frequency, footprint);
    float value = 0.5f;
    if (fade > 0.0f) {
      value = Lerp(0.5f,
                   ValueNoise3(x * frequency + 0.37f * k, y * frequency + 0.61f * k,
                               z * frequency + 0.23f * k, seed + 0x9e3779b9U * k),
                   fade);
    }
    sum += amplitude * value;
    remaining -= amplitude;
    amplitude *= gain;
    frequency *= 2.0f;
    // Every octave lies in [0, 1]: the final value lies in [sum, sum + remaining] / norm.
    if ((sum + remaining) < lo * norm || sum > hi * norm) break;
  }
  return sum / norm;
}

// Stretches an fBm value (mean 0.5, spread about 0.1) to use most of [0, 1].
inline float Contrast(float n, float gain = 3.0f) { return Clamp01(0.5f + (n - 0.5f) * gain); }

// ---- Box-filtered shapes: the fraction of a pixel of width w centred on x inside a shape.

inline float BoxCoverage(float x, float lo, float hi, float w) {
  return Clamp01((std::min(x + 0.5f * w, hi) - std::max(x - 0.5f * w, lo)) / w);
}

// Stripes [k period, k period + duty period) for all integers k.
inline float StripeIntegral(float x, float period, float duty) {
  const float k = Floor(x / period);
  return k * duty * period + std::min(x - k * period, duty * period);
}
inline float StripeCoverage(float x, float period, float duty, float w) {
  return (StripeIntegral(x + 0.5f * w, period, duty) - StripeIntegral(x - 0.5f * w, period, duty)) /
         w;
}

// ---- Colours.

struct Rgb {
  float r = 0, g = 0, b = 0;
};
inline Rgb operator+(Rgb a, Rgb b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }
inline Rgb operator*(Rgb a, float s) { return {a.r * s, a.g * s, a.b * s}; }
inline Rgb Blend(Rgb a, Rgb b, float t) {
  return {Lerp(a.r, b.r, t), Lerp(a.g, b.g, t), Lerp(a.b, b.b, t)};
}

constexpr Rgb kWallColours[] = {
    {0.55f, 0.26f, 0.19f}, {0.78f, 0.68f, 0.50f}, {0.60f, 0.60f, 0.57f}, {0.86f, 0.84f, 0.78f},
    {0.30f, 0.32f, 0.35f}, {0.26f, 0.45f, 0.46f}, {0.76f, 0.56f, 0.27f}, {0.55f, 0.65f, 0.76f},
    {0.80f, 0.55f, 0.55f}, {0.45f, 0.38f, 0.32f}, {0.70f, 0.74f, 0.62f}, {0.92f, 0.90f, 0.86f}};
constexpr Rgb kVividColours[] = {
    {0.05f, 0.05f, 0.06f}, {0.96f, 0.96f, 0.94f}, {0.85f, 0.10f, 0.10f}, {0.98f, 0.82f, 0.10f},
    {0.10f, 0.25f, 0.75f}, {0.10f, 0.60f, 0.25f}, {0.95f, 0.50f, 0.08f}, {0.75f, 0.15f, 0.60f}};
constexpr int kNumWallColours = sizeof(kWallColours) / sizeof(kWallColours[0]);
constexpr int kNumVividColours = sizeof(kVividColours) / sizeof(kVividColours[0]);

Rgb Jitter(SceneRandom& random, Rgb c, float amount) {
  return {Clamp01(c.r + random.Uniform(-amount, amount)),
          Clamp01(c.g + random.Uniform(-amount, amount)),
          Clamp01(c.b + random.Uniform(-amount, amount))};
}

// ---- The scene.

struct Sign {
  bool present = false;
  float s0 = 0, s1 = 0, y0 = 0, y1 = 0;  // Rectangle on the facade [m].
  int pattern = 0;                       // 0 checkerboard, 1 block code, 2 stripes, 3 rings.
  float cell = 0.5f;                     // Cell size or stripe period [m].
  Rgb colours[3];
  std::uint32_t hash = 0;
};

// A facade (or a gap) spanning layout longitudes [lon0, lon1).
struct Building {
  bool gap = true;
  double lon0 = 0, lon1 = 0;  // [rad]
  float distance = 0;         // Horizontal distance of the facade plane at its centre [m].
  float height = 0;           // [m]
  float width = 0;            // [m]
  float top_lat = 0;          // Elevation of the roof line at the centre [rad].
  Rgb wall, frame, awning;
  int style = 0;  // 0 punched windows, 1 curtain wall, 2 ribbon windows.
  float floor_height = 3, bay_width = 2.5f, window_width = 1.2f, window_height = 1.5f, sill = 0.9f;
  float ground_floor = 0;  // Height of the shop floor, 0 for none [m].
  float haze = 0;          // Blend towards the horizon colour.
  std::uint32_t hash = 0;
  Sign sign;
};

struct Ring {
  std::vector<Building> segments;
  std::vector<double> starts;  // segments[i].lon0, ascending, starts[0] = 0.

  // Index of the building at layout longitude lon in [0, 2 pi), -1 for a gap.
  int At(double lon) const {
    const auto it = std::upper_bound(starts.begin(), starts.end(), lon);
    const int i = static_cast<int>(it - starts.begin()) - 1;
    return i < 0 || segments[i].gap ? -1 : i;
  }
};

struct Scene {
  double phase = 0;  // Layout longitude = longitude + pi + phase (mod 2 pi).
  Ring near, far;
  float hill_base_lat = 0, hill_low = 0, hill_amplitude = 0;  // [rad]
  Rgb sky_horizon, sky_zenith, cloud_light, cloud_dark;
  float cloud_cover = 0.5f;
  Rgb forest, field, grass, dirt, grout;
  Rgb tiles[3];
  float plaza_radius = 30, tile_size = 0.5f;
  float tile_offset_x = 0,
        tile_offset_z = 0;  // Of the tile grid, so the nadir is not a corner [m].
  std::uint32_t seed_cloud = 0, seed_cloud_shade = 0, seed_hill = 0, seed_hill_texture = 0,
                seed_ground = 0, seed_plaza = 0, seed_decals = 0;
};

Sign MakeSign(SceneRandom& random, float s_lo, float s_hi, float y_lo, float y_hi, bool logo) {
  Sign sign;
  const float width = logo ? random.Uniform(8, 16) : random.Uniform(3, 9);
  const float height = logo ? width * random.Uniform(0.6, 1.0) : random.Uniform(1.4, 3.5);
  if (s_hi - s_lo < width || y_hi - y_lo < height) return sign;
  sign.present = true;
  sign.s0 = random.Uniform(s_lo, s_hi - width);
  sign.s1 = sign.s0 + width;
  sign.y0 = random.Uniform(y_lo, y_hi - height);
  sign.y1 = sign.y0 + height;
  sign.pattern = logo ? 1 : random.Index(4);
  sign.cell = logo ? width / random.Uniform(4, 7) : random.Uniform(0.3, 0.7);
  // Three different colours: steps of 1-3 round the palette of 8.
  const int first = random.Index(kNumVividColours);
  const int second = first + 1 + random.Index(3);
  const int third = second + 1 + random.Index(3);
  sign.colours[0] = kVividColours[first];
  sign.colours[1] = kVividColours[second % kNumVividColours];
  sign.colours[2] = kVividColours[third % kNumVividColours];
  sign.hash = random.Bits();
  return sign;
}

// Lays out a ring of buildings and gaps over [0, 2 pi), then scales it to close exactly.
Ring MakeRing(SceneRandom& random, bool far) {
  Ring ring;
  double position = 0;
  while (position < 2 * kPi) {
    Building b;
    const bool after_gap = !ring.segments.empty() && ring.segments.back().gap;
    if (!after_gap && random.Chance(far ? 0.35 : 0.18)) {
      b.gap = true;
      b.lon0 = position;
      b.lon1 = position + random.Uniform(far ? 0.05 : 0.04, far ? 0.3 : 0.18);
    } else {
      b.gap = false;
      b.distance = far ? random.Uniform(150, 400) : random.Uniform(25, 70);
      const float width = far ? random.Uniform(18, 60) : random.Uniform(12, 36);
      b.lon0 = position;
      b.lon1 = position + width / b.distance;
      b.top_lat = static_cast<float>(far ? random.Uniform(4, 16) : random.Uniform(7, 30)) * kDeg;
    }
    position = b.lon1;
    ring.segments.push_back(b);
  }
  const double scale = 2 * kPi / position;
  for (Building& b : ring.segments) {
    b.lon0 *= scale;
    b.lon1 *= scale;
    ring.starts.push_back(b.lon0);
  }
  ring.segments.back().lon1 = 2 * kPi;

  for (Building& b : ring.segments) {
    if (b.gap) continue;
    b.width = static_cast<float>(2 * b.distance * std::tan(0.5 * (b.lon1 - b.lon0)));
    b.height = kCameraHeight + b.distance * std::tan(b.top_lat);
    b.wall = Jitter(random, kWallColours[random.Index(kNumWallColours)], 0.05f);
    b.frame = random.Chance(0.5) ? b.wall * 0.55f : Rgb{0.9f, 0.9f, 0.88f};
    b.awning = kVividColours[2 + random.Index(kNumVividColours - 2)];
    b.hash = random.Bits();
    b.haze = std::min(0.6f, b.distance / kHazeDistance);
    const double style_draw = random.Uniform01();
    b.style = far ? (style_draw < 0.5 ? 2 : style_draw < 0.8 ? 1 : 0) : (style_draw < 0.7 ? 0 : 1);
    b.floor_height = random.Uniform(2.9, 3.8);
    if (b.style == 0) {
      b.bay_width = far ? random.Uniform(3, 4.5) : random.Uniform(1.8, 3.2);
      b.window_width = b.bay_width * random.Uniform(0.4, 0.7);
      b.window_height = b.floor_height * random.Uniform(0.4, 0.6);
    } else if (b.style == 1) {
      b.bay_width = far ? random.Uniform(2.5, 4) : random.Uniform(1.2, 1.8);
      b.window_width = b.bay_width - random.Uniform(0.1, 0.2);
      b.window_height = b.floor_height - random.Uniform(0.5, 0.9);
    } else {
      b.bay_width = random.Uniform(2, 3.5);
      b.window_width = b.bay_width - 0.15f;
      b.window_height = b.floor_height * random.Uniform(0.45, 0.6);
    }
    b.sill = 0.55f * (b.floor_height - b.window_height);
    b.ground_floor = !far && b.style == 0 && random.Chance(0.7) ? random.Uniform(3.8, 4.8) : 0;
    if (far) {
      if (random.Chance(0.4)) {
        b.sign = MakeSign(random, 1, b.width - 1, b.height - 22, b.height - 2, /*logo=*/true);
      }
    } else if (random.Chance(0.6)) {
      b.sign = MakeSign(random, 1, b.width - 1, std::max(b.ground_floor, 1.0f) + 0.4f,
                        b.height - 1.5f, /*logo=*/false);
    }
  }
  return ring;
}

Scene MakeScene(std::uint64_t seed) {
  SceneRandom random(seed);
  Scene scene;
  scene.phase = random.Uniform(0, 2 * kPi);
  scene.near = MakeRing(random, /*far=*/false);
  scene.far = MakeRing(random, /*far=*/true);
  scene.hill_base_lat = -std::atan(kCameraHeight / kHillDistance);
  scene.hill_low = static_cast<float>(random.Uniform(0.8, 2.0) * kDeg);
  scene.hill_amplitude = static_cast<float>(random.Uniform(4, 9) * kDeg);
  scene.sky_zenith = Jitter(random, {0.18f, 0.36f, 0.72f}, 0.04f);
  scene.sky_horizon = Jitter(random, {0.70f, 0.80f, 0.90f}, 0.03f);
  scene.cloud_light = {0.97f, 0.97f, 0.98f};
  scene.cloud_dark = Jitter(random, {0.55f, 0.58f, 0.64f}, 0.04f);
  scene.cloud_cover = random.Uniform(0.45, 0.53);
  scene.forest = Jitter(random, {0.13f, 0.25f, 0.11f}, 0.03f);
  scene.field = Jitter(random, {0.55f, 0.56f, 0.26f}, 0.05f);
  scene.grass = Jitter(random, {0.25f, 0.42f, 0.14f}, 0.04f);
  scene.dirt = Jitter(random, {0.50f, 0.40f, 0.28f}, 0.04f);
  scene.grout = {0.18f, 0.17f, 0.16f};
  scene.tiles[0] = Jitter(random, {0.70f, 0.66f, 0.60f}, 0.05f);
  scene.tiles[1] = Jitter(random, {0.62f, 0.38f, 0.28f}, 0.05f);
  scene.tiles[2] = Jitter(random, {0.42f, 0.44f, 0.47f}, 0.05f);
  scene.plaza_radius = random.Uniform(22, 34);
  scene.tile_size = random.Uniform(0.4, 0.65);
  scene.tile_offset_x = random.Uniform(0.2, 0.8) * scene.tile_size;
  scene.tile_offset_z = random.Uniform(0.2, 0.8) * scene.tile_size;
  scene.seed_cloud = random.Bits();
  scene.seed_cloud_shade = random.Bits();
  scene.seed_hill = random.Bits();
  scene.seed_hill_texture = random.Bits();
  scene.seed_ground = random.Bits();
  scene.seed_plaza = random.Bits();
  scene.seed_decals = random.Bits();
  return scene;
}

// ---- Shading, per layer. `a` is the angular size of a panorama pixel [rad].

// The pane of a window with hash h; y_in_window from its sill [m].
Rgb WindowGlass(std::uint32_t h, int style, float y_in_window, float window_height) {
  const float kind = ToUnit(h);
  const float tone = ToUnit(HashMix(h + 1));
  const float t = y_in_window / window_height;  // 0 at the sill.
  if (style == 1 || style == 2) {               // Tinted panels, now and then a lit one.
    if (kind < 0.12f) return Rgb{0.95f, 0.86f, 0.58f} * (0.8f + 0.2f * tone);
    return Blend(Rgb{0.10f, 0.18f, 0.24f}, Rgb{0.45f, 0.58f, 0.70f}, 0.3f * tone + 0.5f * t);
  }
  if (kind < 0.38f) return Rgb{0.07f, 0.09f, 0.13f} * (1.0f + tone);         // Dark.
  if (kind < 0.62f) return Rgb{0.96f, 0.84f, 0.52f} * (0.8f + 0.2f * tone);  // Lit.
  if (kind < 0.84f) {                                                        // Sky reflection.
    return Blend(Rgb{0.35f, 0.45f, 0.58f}, Rgb{0.75f, 0.82f, 0.90f}, t * (0.6f + 0.4f * tone));
  }
  // A curtain.
  return Blend(kWallColours[h % kNumWallColours], Rgb{0.95f, 0.95f, 0.95f}, 0.5f * tone);
}

Rgb ShadeSign(const Sign& sign, float s, float y, float w) {
  const float u = s - sign.s0, v = y - sign.y0;
  Rgb c;
  switch (sign.pattern) {
    case 0:
    case 1: {
      const int i = FloorInt(u / sign.cell);
      const int j = FloorInt(v / sign.cell);
      if (sign.pattern == 0) {
        c = ((i + j) & 1) ? sign.colours[0] : sign.colours[1];
      } else {
        c = sign.colours[Hash2(i, j, sign.hash) % 3];
      }
      // Cells too small for the pixel fade to the pattern's mean.
      const float detail = Clamp01(sign.cell / w * 0.5f - 0.5f);
      const Rgb mean =
          (sign.colours[0] + sign.colours[1] + (sign.pattern == 1 ? sign.colours[2] : Rgb{})) *
          (sign.pattern == 1 ? 1.0f / 3 : 0.5f);
      c = Blend(mean, c, detail);
      break;
    }
    case 2: {
      const float k = StripeCoverage((u + v) * 0.70710678f, sign.cell, 0.5f, w);
      c = Blend(sign.colours[1], sign.colours[0], k);
      break;
    }
    default: {
      const float cu = 0.5f * (sign.s1 - sign.s0), cv = 0.5f * (sign.y1 - sign.y0);
      const float r = std::hypot(u - cu, v - cv);
      c = Blend(sign.colours[1], sign.colours[0], StripeCoverage(r, sign.cell, 0.5f, w));
      break;
    }
  }
  // A dark frame.
  const float frame = 0.12f;
  const float inner = BoxCoverage(u, frame, sign.s1 - sign.s0 - frame, w) *
                      BoxCoverage(v, frame, sign.y1 - sign.y0 - frame, w);
  return Blend(Rgb{0.08f, 0.08f, 0.08f}, c, inner);
}

// A facade at (s, y) metres (along it, above the ground); w: pixel footprint [m].
Rgb ShadeFacade(const Building& b, float s, float y, float w, const Rgb& haze_colour) {
  const float grime = Fbm2(s * 0.6f, y * 0.6f, b.hash, 6, w * 0.6f);
  Rgb c = b.wall * (0.75f + 0.5f * grime);
  const float margin = 0.6f;
  const float top = b.height - 1.0f;
  // Cornice under the roof line.
  c = Blend(c, b.wall * 0.55f, BoxCoverage(y, top, top + 0.35f, w));
  if (b.ground_floor > 0 && y < b.ground_floor + 0.5f) {
    // Shop front: display windows under a striped awning.
    const float bay = 2 * b.bay_width;
    const float k = Floor((s - margin) / bay);
    const float x = s - margin - k * bay;
    const float glass = BoxCoverage(x, 0.3f, bay - 0.3f, w) *
                        BoxCoverage(y, 0.3f, b.ground_floor - 1.3f, w) *
                        BoxCoverage(s, margin, b.width - margin, w);
    const std::uint32_t h = Hash2(static_cast<int>(k), -1, b.hash);
    const Rgb display = Blend(Rgb{0.12f, 0.12f, 0.14f}, Rgb{0.9f, 0.85f, 0.7f}, ToUnit(h));
    c = Blend(c, display, glass);
    const float awning = BoxCoverage(y, b.ground_floor - 1.2f, b.ground_floor - 0.5f, w);
    const float stripes = StripeCoverage(s, 0.8f, 0.5f, w);
    c = Blend(c, Blend(Rgb{0.95f, 0.95f, 0.93f}, b.awning, stripes), awning);
  } else if (y < top) {
    const float y_base = b.ground_floor > 0 ? b.ground_floor + 0.5f : 0.4f;
    const float floor_k = Floor((y - y_base) / b.floor_height);
    const float yl = y - y_base - floor_k * b.floor_height;
    const float bay_k = Floor((s - margin) / b.bay_width);
    const float xl = s - margin - bay_k * b.bay_width;
    const float x0 = 0.5f * (b.bay_width - b.window_width), x1 = x0 + b.window_width;
    const float y0 = b.sill, y1 = b.sill + b.window_height;
    // Only whole windows: inside the margins and below the cornice.
    const float inside = BoxCoverage(s, margin, b.width - margin, w) *
                         BoxCoverage(y, y_base, top - 0.3f, w) *
                         (bay_k * b.bay_width + x1 + margin <= b.width - margin ? 1.0f : 0.0f) *
                         (y_base + floor_k * b.floor_height + y1 <= top ? 1.0f : 0.0f);
    const float window = BoxCoverage(xl, x0, x1, w) * BoxCoverage(yl, y0, y1, w) * inside;
    if (window > 0) {
      const float f = b.style == 0 ? 0.09f : 0.05f;
      const float pane = BoxCoverage(xl, x0 + f, x1 - f, w) * BoxCoverage(yl, y0 + f, y1 - f, w);
      const std::uint32_t h =
          Hash2(static_cast<int>(bay_k), static_cast<int>(floor_k), b.hash ^ 0x5bd1e995U);
      Rgb glass = WindowGlass(h, b.style, yl - y0, b.window_height);
      if (b.style == 0) {
        // A blind over the top of some windows, a mullion in the middle of others.
        const float blind = ToUnit(HashMix(h + 2)) * 0.7f * b.window_height;
        glass = Blend(glass, Rgb{0.85f, 0.80f, 0.68f}, BoxCoverage(yl, y1 - blind, y1, w));
        if (ToUnit(HashMix(h + 3)) < 0.5f) {
          const float mid = 0.5f * (x0 + x1);
          glass = Blend(glass, b.frame, BoxCoverage(xl, mid - 0.04f, mid + 0.04f, w));
        }
      }
      // Windows smaller than a few pixels fade to a mean.
      const float detail = Clamp01(b.window_width / w * 0.25f - 0.25f);
      glass = Blend(Rgb{0.35f, 0.38f, 0.42f}, glass, detail);
      c = Blend(c, Blend(b.frame, glass, pane / std::max(window, 1e-6f)), window);
    }
  }
  if (b.sign.present) {
    const float cover =
        BoxCoverage(s, b.sign.s0, b.sign.s1, w) * BoxCoverage(y, b.sign.y0, b.sign.y1, w);
    if (cover > 0) c = Blend(c, ShadeSign(b.sign, s, y, w), cover);
  }
  // A darker base where the facade meets the ground.
  c = c * (1.0f - 0.35f * BoxCoverage(y, -1.0f, 0.3f, w));
  return Blend(c, haze_colour, b.haze);
}

Rgb ShadeGround(const Scene& sc, float x, float z, float w, const Rgb& haze_colour) {
  const float r = std::hypot(x, z);
  // The plaza, a ragged disc of tiles, in grass and dirt.
  const float edge = r + 16.0f * (Fbm2(x / 20, z / 20, sc.seed_plaza, 4, w / 20) - 0.5f);
  const float plaza = Clamp01((sc.plaza_radius - edge) / std::max(w, 0.25f) + 0.5f);
  Rgb c;
  if (plaza < 1) {
    const float n = Fbm2(x * 0.2f, z * 0.2f, sc.seed_ground, 16, w * 0.2f, 0.6f);
    const float patches = Fbm2(x * 0.03f, z * 0.03f, sc.seed_ground + 7, 4, w * 0.03f);
    c = Blend(sc.grass, sc.dirt, SmoothStep(0.4f, 0.6f, patches)) * (0.5f + Contrast(n, 2.5f));
  }
  if (plaza > 0) {
    const float ts = sc.tile_size;
    const float zt = z + sc.tile_offset_z;
    const float row = Floor(zt / ts);
    // Running bond: every other row shifted by half a tile.
    const float xt = x + sc.tile_offset_x + (static_cast<int>(row) & 1 ? 0.5f * ts : 0.0f);
    const float col = Floor(xt / ts);
    const float xl = xt - col * ts, zl = zt - row * ts;
    const std::uint32_t h = Hash2(static_cast<int>(col), static_cast<int>(row), sc.seed_plaza);
    const float speckle = Fbm2(x * 5, z * 5, sc.seed_plaza + 3, 5, w * 5);
    Rgb tile = sc.tiles[h % 3] * ((0.7f + 0.45f * ToUnit(HashMix(h))) * (0.6f + 0.8f * speckle));
    const float mean_tile_scale = 0.925f;
    const Rgb mean_tile = (sc.tiles[0] + sc.tiles[1] + sc.tiles[2]) * (mean_tile_scale / 3);
    const float grout = 0.025f;
    const float inner =
        BoxCoverage(xl, grout, ts - grout, w) * BoxCoverage(zl, grout, ts - grout, w);
    Rgb paving = Blend(sc.grout, tile, inner);
    const float mean_inner = Clamp01(1 - 4 * grout / ts);
    paving = Blend(Blend(sc.grout, mean_tile, mean_inner), paving, Clamp01(ts / w * 0.5f - 0.5f));
    // Pebbles and pits: at most one dark or light dot per 12 cm cell, inside it.
    constexpr float kPebbleCell = 0.12f;
    const float px = Floor(x / kPebbleCell), pz = Floor(z / kPebbleCell);
    const std::uint32_t hp = Hash2(static_cast<int>(px), static_cast<int>(pz), sc.seed_plaza + 11);
    if (ToUnit(hp) < 0.55f) {
      const std::uint32_t h1 = HashMix(hp), h2 = HashMix(h1), h3 = HashMix(h2);
      const float radius = (0.12f + 0.22f * ToUnit(h1)) * kPebbleCell;
      const float margin = radius / kPebbleCell;
      const float cx = (px + margin + (1 - 2 * margin) * ToUnit(h2)) * kPebbleCell;
      const float cz = (pz + margin + (1 - 2 * margin) * ToUnit(h3)) * kPebbleCell;
      const float cover = Clamp01((radius - std::hypot(x - cx, z - cz)) / w + 0.5f) *
                          Clamp01(2 * radius / w - 1);  // Gone when smaller than a pixel.
      const float tone = (HashMix(h3) & 1) ? 0.5f : 1.45f;
      paving = paving * Lerp(1.0f, tone, cover);
    }
    // Painted marks: at most one disc, ring or square per 4 m cell, inside it.
    constexpr float kCell = 4.0f;
    const float cx = Floor(x / kCell), cz = Floor(z / kCell);
    const std::uint32_t hd = Hash2(static_cast<int>(cx), static_cast<int>(cz), sc.seed_decals);
    if (ToUnit(hd) < 0.35f) {
      const std::uint32_t h1 = HashMix(hd), h2 = HashMix(h1), h3 = HashMix(h2);
      const float radius = 0.4f + 0.6f * ToUnit(h1);
      const float px = (cx + 0.3f + 0.4f * ToUnit(h2)) * kCell;
      const float pz = (cz + 0.3f + 0.4f * ToUnit(h3)) * kCell;
      const Rgb paint = kVividColours[1 + HashMix(h3) % (kNumVividColours - 1)];
      const int shape = static_cast<int>(HashMix(h3 + 1) % 3);
      const float dx = x - px, dz = z - pz;
      float cover = 0;
      if (shape == 0) {
        cover = Clamp01((radius - std::hypot(dx, dz)) / w + 0.5f);
      } else if (shape == 1) {
        const float d = std::abs(std::hypot(dx, dz) - 0.75f * radius);
        cover = Clamp01((0.18f * radius - d) / w + 0.5f);
      } else {
        cover = BoxCoverage(dx, -radius, radius, w) * BoxCoverage(dz, -radius, radius, w);
      }
      paving = Blend(paving, paint * (0.8f + 0.4f * speckle), cover);
    }
    c = Blend(c, paving, plaza);
  }
  return Blend(c, haze_colour, std::min(0.7f, r / kHazeDistance));
}

Rgb ShadeHill(const Scene& sc, float dx, float dy, float dz, float lat, float hill_top, float a) {
  constexpr float kScale = 150;  // Noise cells per radian.
  const float n = Fbm3(dx * kScale, dy * kScale, dz * kScale, sc.seed_hill_texture, 7, a * kScale);
  const float fields = Fbm3(dx * 25, dy * 25, dz * 25, sc.seed_hill_texture + 1, 3, a * 25);
  Rgb c = Blend(sc.forest, sc.field, SmoothStep(0.45f, 0.58f, fields));
  c = c * (0.55f + Contrast(n, 2.5f) * 0.9f);
  // Distant ridges are hazier than the foot of the hills.
  const float height =
      Clamp01((lat - sc.hill_base_lat) / std::max(hill_top - sc.hill_base_lat, 1e-4f));
  return Blend(c, sc.sky_horizon, 0.3f + 0.15f * height);
}

Rgb ShadeSky(const Scene& sc, float dx, float dy, float dz, float lat, float a) {
  const float t = std::sqrt(Clamp01(lat / static_cast<float>(0.5 * kPi)));
  Rgb base = Blend(sc.sky_horizon, sc.sky_zenith, t);
  // Thin wisps, stretched along the horizon, over the blue.
  const float wisp_lo = 0.56f, wisp_hi = 0.68f;
  const float wisps =
      Fbm3Band(dx * 5, dy * 24, dz * 5, sc.seed_cloud + 17, 7, a * 24, 0.6f, wisp_lo, wisp_hi);
  base = Blend(base, sc.cloud_light, 0.45f * SmoothStep(wisp_lo, wisp_hi, wisps));
  constexpr float kScale = 2.5f;
  const float lo = sc.cloud_cover, hi = sc.cloud_cover + 0.06f;
  const float n = Fbm3Band(dx * kScale, dy * kScale * 1.6f, dz * kScale, sc.seed_cloud, 10,
                           a * kScale, 0.55f, lo, hi);
  const float cover = SmoothStep(lo, hi, n);
  if (cover <= 0) return base;
  const float shade = Fbm3(dx * 8, dy * 8, dz * 8, sc.seed_cloud_shade, 7, a * 8, 0.62f);
  const Rgb cloud = Blend(sc.cloud_dark, sc.cloud_light, Contrast(shade, 3.0f));
  return Blend(base, cloud, 0.95f * cover);
}

// ---- Layers and the per-pixel driver.

// Where a column's vertical plane of rays meets a facade plane.
struct FacadeHit {
  int index = -1;                   // Into the ring's segments, -1 for none.
  float distance = 0;               // Horizontal, along the rays [m].
  float obliquity = 1;              // 1 / cos of the angle between rays and facade normal.
  float s = 0;                      // Along the facade from its left end [m].
  float base_lat = 0, top_lat = 0;  // Where the rays meet its foot and its roof line [rad].
};

struct Column {
  float sin_lon = 0, cos_lon = 1;
  FacadeHit near, far;
  float hill_top = 0;  // [rad]
};

struct Row {
  float lat = 0, sin_lat = 0, cos_lat = 1;
};

enum Layer : int { kGround = 0, kSky = 1, kHill = 2, kNear = 1 << 16, kFar = 2 << 16 };

int LayerAt(const Scene& sc, const Column& c, float lat) {
  float ground_limit;
  if (c.near.index >= 0) {
    if (lat < c.near.base_lat) return kGround;
    if (lat < c.near.top_lat) return kNear + c.near.index;
    ground_limit = c.near.base_lat;
  } else {
    ground_limit = c.far.index >= 0 ? c.far.base_lat : sc.hill_base_lat;
  }
  if (lat < ground_limit) return kGround;
  if (c.far.index >= 0 && lat < c.far.top_lat) return kFar + c.far.index;
  if (lat < c.hill_top) return kHill;
  return kSky;
}

Rgb Shade(const Scene& sc, int layer, const Column& c, const Row& r, float a) {
  const float dx = r.cos_lat * c.sin_lon, dy = -r.sin_lat, dz = r.cos_lat * c.cos_lon;
  const Rgb haze = sc.sky_horizon;
  if (layer == kGround) {
    const float t = kCameraHeight / std::max(dy, 1e-6f);  // Along the ray to the plane y = h.
    const float distance = t * r.cos_lat;                 // Horizontal [m].
    const float footprint = a * std::max(kCameraHeight / (dy * dy), distance);
    return ShadeGround(sc, t * dx, t * dz, footprint, haze);
  }
  if (layer == kSky) return ShadeSky(sc, dx, dy, dz, r.lat, a);
  if (layer == kHill) return ShadeHill(sc, dx, dy, dz, r.lat, c.hill_top, a);
  const bool near = layer < kFar;
  const FacadeHit& hit = near ? c.near : c.far;
  const Building& b = near ? sc.near.segments[hit.index] : sc.far.segments[hit.index];
  const float y = kCameraHeight + hit.distance * std::tan(r.lat);
  const float footprint =
      a * hit.distance * std::max(1.0f / (r.cos_lat * r.cos_lat), hit.obliquity);
  return ShadeFacade(b, hit.s, y, footprint, haze);
}

// A planar facade, its normal through the camera at its centre longitude.
FacadeHit HitFacade(const Ring& ring, double layout_lon) {
  FacadeHit hit;
  hit.index = ring.At(layout_lon);
  if (hit.index < 0) return hit;
  const Building& b = ring.segments[hit.index];
  const double off_centre = layout_lon - 0.5 * (b.lon0 + b.lon1);
  hit.obliquity = static_cast<float>(1.0 / std::cos(off_centre));
  hit.distance = b.distance * hit.obliquity;
  hit.s = static_cast<float>(0.5 * b.width + b.distance * std::tan(off_centre));
  hit.base_lat = std::atan(-kCameraHeight / hit.distance);
  hit.top_lat = std::atan((b.height - kCameraHeight) / hit.distance);
  return hit;
}

Column MakeColumn(const Scene& sc, double u, int width, int height) {
  // The mapping of synth.h: the column's direction on the equator.
  const Vec3 d = compose::DirectionFromEquirect(Vec2(u, 0.5 * height - 0.5), width, height);
  const double lon = std::atan2(d.x(), d.z());
  Column c;
  c.sin_lon = static_cast<float>(std::sin(lon));
  c.cos_lon = static_cast<float>(std::cos(lon));
  double layout = std::fmod(lon + kPi + sc.phase, 2 * kPi);
  if (layout < 0) layout += 2 * kPi;
  if (layout >= 2 * kPi) layout = 0;
  c.near = HitFacade(sc.near, layout);
  c.far = HitFacade(sc.far, layout);
  // The hill line: fBm along a circle in the noise plane, periodic in longitude.
  constexpr float kRadius = 2.5f;
  const float a = static_cast<float>(2 * kPi / width);
  const float n =
      Fbm2(kRadius * c.cos_lon, kRadius * c.sin_lon, sc.seed_hill, 9, a * kRadius, 0.55f);
  c.hill_top = sc.hill_low + sc.hill_amplitude * Contrast(n, 2.0f);
  return c;
}

Row MakeRow(double v, int width, int height) {
  const Vec3 d = compose::DirectionFromEquirect(Vec2(0.5 * width - 0.5, v), width, height);
  const double lat = std::atan2(-d.y(), d.z());
  return Row{static_cast<float>(lat), static_cast<float>(std::sin(lat)),
             static_cast<float>(std::cos(lat))};
}

}  // namespace

std::string ProceduralOptions::Check() const {
  if (height < 8 || height > 16384) {
    return "height must be in [8, 16384] px, got " + std::to_string(height);
  }
  return "";
}

cv::Mat RenderProceduralEquirect(const ProceduralOptions& options) {
  CV_Assert(options.Check().empty());
  const int height = options.height, width = 2 * options.height;
  const Scene scene = MakeScene(options.seed);
  // Tables at the pixel centres and at the 2 x 2 supersampling offsets (+-1/4 pixel).
  constexpr double kOffsets[3] = {-0.25, 0.0, 0.25};
  std::vector<Column> columns[3];
  std::vector<Row> rows[3];
  for (int k = 0; k < 3; ++k) {
    columns[k].resize(width);
    rows[k].resize(height);
  }
  cv::parallel_for_(cv::Range(0, width), [&](const cv::Range& range) {
    for (int u = range.start; u < range.end; ++u) {
      for (int k = 0; k < 3; ++k) columns[k][u] = MakeColumn(scene, u + kOffsets[k], width, height);
    }
  });
  for (int v = 0; v < height; ++v) {
    for (int k = 0; k < 3; ++k) rows[k][v] = MakeRow(v + kOffsets[k], width, height);
  }
  const float a = static_cast<float>(kPi / height);  // Angular size of a pixel [rad].

  cv::Mat pano(height, width, CV_32FC3);
  cv::parallel_for_(
      cv::Range(0, height),
      [&](const cv::Range& range) {
        for (int v = range.start; v < range.end; ++v) {
          float* out = pano.ptr<float>(v);
          for (int u = 0; u < width; ++u) {
            const int l00 = LayerAt(scene, columns[0][u], rows[0][v].lat);
            const int l01 = LayerAt(scene, columns[2][u], rows[0][v].lat);
            const int l10 = LayerAt(scene, columns[0][u], rows[2][v].lat);
            const int l11 = LayerAt(scene, columns[2][u], rows[2][v].lat);
            Rgb c;
            if (l00 == l01 && l00 == l10 && l00 == l11) {
              c = Shade(scene, l00, columns[1][u], rows[1][v], a);
            } else {
              // A layer boundary crosses the pixel: average four samples.
              c = (Shade(scene, l00, columns[0][u], rows[0][v], 0.5f * a) +
                   Shade(scene, l01, columns[2][u], rows[0][v], 0.5f * a) +
                   Shade(scene, l10, columns[0][u], rows[2][v], 0.5f * a) +
                   Shade(scene, l11, columns[2][u], rows[2][v], 0.5f * a)) *
                  0.25f;
            }
            out[3 * u + 0] = Clamp01(c.r);
            out[3 * u + 1] = Clamp01(c.g);
            out[3 * u + 2] = Clamp01(c.b);
          }
        }
      },
      std::max(1, height / 16));
  return pano;
}

bool ParseProceduralSource(const std::string& text, std::uint64_t* seed) {
  constexpr std::string_view kPrefix = "procedural:";
  if (text.size() <= kPrefix.size() || text.compare(0, kPrefix.size(), kPrefix) != 0) return false;
  const char* first = text.data() + kPrefix.size();
  const char* last = text.data() + text.size();
  if (*first < '0' || *first > '9') return false;
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(first, last, value);
  if (error != std::errc() || end != last) return false;
  *seed = value;
  return true;
}

PanoramaSource ProceduralPanoramaSource(std::uint64_t seed, int max_height) {
  PanoramaSource source;
  source.name = "procedural:" + std::to_string(seed);
  source.render = [seed](int height) {
    ProceduralOptions options;
    options.height = height;
    options.seed = seed;
    return RenderProceduralEquirect(options);
  };
  source.min_height = 64;
  source.max_height = std::clamp(max_height, source.min_height, 16384);
  return source;
}

}  // namespace plumb::synth
