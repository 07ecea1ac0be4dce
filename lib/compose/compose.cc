#include "lib/compose/compose.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "blend/feather.h"
#include "blend/multiband.h"
#include "blend/weighted_sum.h"
#include "lib/compose/crop.h"
#include "lib/compose/scratch_file.h"
#include "lib/io/colour.h"
#include "lib/io/image.h"
#include "lib/timing.h"

namespace plumb::compose {
namespace {

constexpr int kMaxDetailLevels = 4;  // Fine bands blended per strip.
constexpr int kMarginUnits = 4;      // Strip margin in units of 2^detail levels px.
// The image in linear light, downscaled by `scale` (1: full resolution).
io::IoStatus LoadLinear(const std::filesystem::path& path, double scale, io::LoadedImage* image) {
  io::LoadOptions load;
  load.scale = std::clamp(scale, 1e-3, 1.0);
  if (const io::IoStatus s = io::LoadImage(path, load, image); !s.ok) return s;
  if (image->pixels.channels() == 1) cv::cvtColor(image->pixels, image->pixels, cv::COLOR_GRAY2RGB);
  if (!image->info.is_float) io::DecodeSrgb(&image->pixels);
  return io::IoStatus::Ok();
}

// Width of the typical overlap, from the low-resolution pieces: the median over overlapping
// pairs of the shared area over the longer side of its bounding box (a strip's width).
double MedianOverlapWidth(const std::vector<WarpedImage>& pieces) {
  std::vector<double> widths;
  for (size_t a = 0; a < pieces.size(); ++a) {
    for (size_t b = a + 1; b < pieces.size(); ++b) {
      if (pieces[a].source == pieces[b].source) continue;
      const cv::Rect shared = pieces[a].Roi() & pieces[b].Roi();
      if (shared.empty()) continue;
      cv::Mat both;
      cv::bitwise_and(pieces[a].mask(shared - pieces[a].corner),
                      pieces[b].mask(shared - pieces[b].corner), both);
      const int area = cv::countNonZero(both);
      if (area == 0) continue;
      const cv::Rect box = cv::boundingRect(both);
      widths.push_back(static_cast<double>(area) / std::max(box.width, box.height));
    }
  }
  if (widths.empty()) return 0;
  std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
  return widths[widths.size() / 2];
}

// Per source, its seam mask on the whole low-resolution canvas, dilated by one pixel so that,
// once upsampled, neighbours along a seam overlap instead of leaving unowned pixels.
std::vector<cv::Mat> SourceSeamMasks(const std::vector<WarpedImage>& pieces,
                                     const std::vector<cv::Mat>& seams, int num_sources,
                                     cv::Size canvas) {
  std::vector<cv::Mat> masks(num_sources);
  for (size_t k = 0; k < pieces.size(); ++k) {
    cv::Mat& mask = masks[pieces[k].source];
    if (mask.empty()) mask = cv::Mat::zeros(canvas, CV_8U);
    seams[k].copyTo(mask(pieces[k].Roi()), seams[k]);
  }
  for (cv::Mat& mask : masks) {
    if (!mask.empty()) cv::dilate(mask, mask, cv::Mat::ones(3, 3, CV_8U));
  }
  return masks;
}

// A full-resolution piece's seam mask: its source's low-resolution mask resampled onto the
// piece's pixels (x_low = (x + 0.5) factor - 0.5), restricted to the piece's valid pixels.
cv::Mat FullResolutionSeam(const cv::Mat& low_mask, double factor, const WarpedImage& piece) {
  cv::Mat seam = cv::Mat::zeros(piece.mask.size(), CV_8U);
  if (low_mask.empty()) return seam;
  const cv::Matx23d low_from_piece(factor, 0, (piece.corner.x + 0.5) * factor - 0.5, 0, factor,
                                   (piece.corner.y + 0.5) * factor - 0.5);
  cv::warpAffine(low_mask, seam, low_from_piece, piece.mask.size(),
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, 0);
  cv::threshold(seam, seam, 127, 255, cv::THRESH_BINARY);
  cv::bitwise_and(seam, piece.mask, seam);
  return seam;
}

// Seconds spent in a scope, added to *total.
class Timer {
 public:
  explicit Timer(double* total) : total_(total), start_(Clock::now()) {}
  ~Timer() { *total_ += SecondsSince(start_); }

 private:
  double* total_;
  Clock::time_point start_;
};

// Where a full-resolution piece's gains come from: the low-resolution piece of its source that
// overlaps it most (both in full-resolution canvas pixels).
struct LowPiece {
  int index = 0;  // In the vector given to ComputeGains.
  cv::Rect rect;  // Full-resolution canvas pixels.
};

// Multiplies piece by its gains: its source's, or the block gains of the low-resolution piece
// resampled over that piece's full-resolution rectangle (so a piece cut by a strip gets its part).
void ApplyPieceGains(const Gains& gains, const std::vector<LowPiece>& low, WarpedImage* piece) {
  const LowPiece* best = nullptr;
  int best_area = -1;
  for (const LowPiece& candidate : low) {
    const int area = (candidate.rect & piece->Roi()).area();
    if (area > best_area) best = &candidate, best_area = area;
  }
  if (best == nullptr || best->index >= static_cast<int>(gains.block_gains.size()) ||
      gains.block_gains[best->index].empty()) {
    ApplyGains(gains, -1, piece);
    return;
  }
  // cv::resize's bilinear mapping of the block grid onto the low piece's rectangle, shifted to
  // the piece: block = (x - rect.x + 0.5) * cols / rect.width - 0.5.
  const cv::Mat& blocks = gains.block_gains[best->index];
  const double sx = static_cast<double>(blocks.cols) / best->rect.width;
  const double sy = static_cast<double>(blocks.rows) / best->rect.height;
  const cv::Matx23d block_from_piece(sx, 0, (piece->corner.x - best->rect.x + 0.5) * sx - 0.5, 0,
                                     sy, (piece->corner.y - best->rect.y + 0.5) * sy - 0.5);
  cv::Mat map;
  cv::warpAffine(blocks, map, block_from_piece, piece->pixels.size(),
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  cv::multiply(piece->pixels, map, piece->pixels);
}

// The rows of a finished canvas (pixels, mask: canvas-sized or views) inside crop, to the sink
// in runs of `rows`.
std::string EmitRows(const Canvas& canvas, const cv::Mat& pixels, const cv::Mat& mask,
                     const cv::Rect& crop, int rows, const RowSink& sink, double* seconds) {
  Timer timer(seconds);
  for (int y = 0; y < crop.height; y += rows) {
    const int n = std::min(rows, crop.height - y);
    const cv::Rect part(crop.x, crop.y + y, crop.width, n);
    ComposedRows out{&canvas, crop, y, pixels(part), mask(part)};
    if (std::string e = sink(out); !e.empty()) return e;
  }
  return "";
}

// What the low-resolution pass leaves for the full-resolution one.
struct LowResolution {
  Gains gains;
  double factor = 1;                          // Low canvas width / canvas width.
  std::vector<cv::Mat> seam_masks;            // Per source, on the low canvas (SourceSeamMasks).
  std::vector<std::vector<LowPiece>> pieces;  // Per source.
};

// One full-resolution piece: source index, gains and seam, ready to feed.
cv::Mat PrepareSeam(const LowResolution& low, bool exposure, WarpedImage* piece) {
  if (exposure) ApplyPieceGains(low.gains, low.pieces[piece->source], piece);
  return FullResolutionSeam(low.seam_masks[piece->source], low.factor, *piece);
}

// A source's pieces with their seams, as one piece when a full 360 canvas cuts the image at its
// left/right edge: the right-hand piece moved left by the canvas width and joined to the left-hand
// one (corner.x < 0), so that a blender sees the image whole across the edge.
void JoinAcrossEdge(int width, std::vector<WarpedImage>* pieces, std::vector<cv::Mat>* seams) {
  if (pieces->size() != 2) return;
  WarpedImage& a = (*pieces)[0];
  WarpedImage& b = (*pieces)[1];
  WarpedImage* left = a.corner.x == 0 ? &a : &b;
  WarpedImage* right = left == &a ? &b : &a;
  if (left->corner.x != 0 || right->Roi().br().x != width) return;
  const cv::Rect moved = right->Roi() - cv::Point(width, 0);
  const cv::Rect joined = moved | left->Roi();
  WarpedImage piece;
  piece.source = left->source;
  piece.corner = joined.tl();
  piece.pixels = cv::Mat::zeros(joined.size(), CV_32FC3);
  piece.mask = cv::Mat::zeros(joined.size(), CV_8U);
  cv::Mat seam = cv::Mat::zeros(joined.size(), CV_8U);
  const cv::Mat& left_seam = left == &a ? (*seams)[0] : (*seams)[1];
  const cv::Mat& right_seam = left == &a ? (*seams)[1] : (*seams)[0];
  auto place = [&](const WarpedImage& part, const cv::Mat& part_seam, cv::Point corner) {
    const cv::Rect to = cv::Rect(corner, part.pixels.size()) - joined.tl();
    part.pixels.copyTo(piece.pixels(to));
    part.mask.copyTo(piece.mask(to));
    part_seam.copyTo(seam(to));
  };
  place(*left, left_seam, left->corner);
  place(*right, right_seam, moved.tl());
  pieces->assign(1, std::move(piece));
  seams->assign(1, seam);
}

// Columns the whole-canvas blend reaches beyond each edge of a full 360 canvas: more than the
// blend's reach (a few times 2^levels for multiband, the ramp for feather), on the 2^levels grid.
int WrapMargin(const ComposeOptions& options, int levels, int width) {
  if (options.blend == BlendMethod::kMultiBand) return std::min(width, kMarginUnits << levels);
  if (options.blend == BlendMethod::kFeather) {
    blend::FeatherOptions feather;
    return std::min(width, static_cast<int>(std::ceil(2.0 / feather.sharpness)) + 2);
  }
  return 0;
}

// The whole canvas in one piece (the blenders' own accumulation). On a full 360 canvas the
// blender's rectangle reaches a margin beyond the left and right edges, fed with the pieces
// moved by the canvas width, so that the seam at +-180 degrees blends like any other; the
// canvas' own columns are kept.
std::string ComposeWhole(const std::vector<ComposeImage>& images, const ComposeOptions& options,
                         const LowResolution& low, const RowSink& sink, ComposeResult* result) {
  const Canvas& canvas = result->canvas;
  const cv::Rect canvas_rect(0, 0, canvas.width, canvas.height);
  const int margin = canvas.full_360 ? WrapMargin(options, result->levels, canvas.width) : 0;
  const cv::Rect blend_rect(-margin, 0, canvas.width + 2 * margin, canvas.height);
  std::optional<blend::MultiBandBlender> multiband;
  std::optional<blend::FeatherBlender> feather;
  if (options.blend == BlendMethod::kMultiBand) {
    blend::MultiBandOptions multiband_options;
    multiband_options.levels = result->levels;
    multiband.emplace(blend_rect, multiband_options);
  } else {
    blend::FeatherOptions feather_options;
    if (options.blend == BlendMethod::kNone) feather_options.sharpness = 1.0;
    feather.emplace(blend_rect, feather_options);
  }
  const int n = static_cast<int>(images.size());
  double warp_s = 0, blend_s = 0;
  if (options.progress) options.progress("warp", 0, n);
  for (int i = 0; i < n; ++i) {
    std::vector<WarpedImage> pieces;
    {
      Timer timer(&warp_s);
      const double scale =
          std::min(1.0, 2.0 * canvas.pixels_per_radian / images[i].camera.focal_px);
      io::LoadedImage loaded;
      if (const io::IoStatus s = LoadLinear(images[i].path, scale, &loaded); !s.ok) return s.error;
      pieces = WarpImage(loaded.pixels, loaded.scale, images[i].camera, canvas, options.warp);
    }
    std::vector<cv::Mat> seams;
    for (WarpedImage& piece : pieces) {
      piece.source = i;
      seams.push_back(PrepareSeam(low, options.exposure, &piece));
    }
    if (canvas.full_360) JoinAcrossEdge(canvas.width, &pieces, &seams);
    Timer timer(&blend_s);
    for (size_t k = 0; k < pieces.size(); ++k) {
      for (const int shift : {0, -canvas.width, canvas.width}) {
        const cv::Point corner = pieces[k].corner + cv::Point(shift, 0);
        if ((cv::Rect(corner, pieces[k].pixels.size()) & blend_rect).empty()) continue;
        if (multiband) multiband->Feed(pieces[k].pixels, pieces[k].mask, seams[k], corner);
        if (feather) feather->Feed(pieces[k].pixels, pieces[k].mask, seams[k], corner);
      }
    }
    if (options.progress) options.progress("warp", i + 1, n);
  }
  cv::Mat pixels, mask;
  {
    if (options.progress) options.progress("blend", 0, 1);
    Timer timer(&blend_s);
    if (multiband) multiband->Blend(&pixels, &mask);
    if (feather) feather->Blend(&pixels, &mask);
    const cv::Rect own = canvas_rect + cv::Point(margin, 0);
    pixels = pixels(own);
    mask = mask(own);
  }
  if (options.progress) options.progress("blend", 1, 1);
  result->timings.full_resolution = warp_s;
  result->timings.blend = blend_s;
  result->crop = options.crop ? LargestValidRectangle(mask) : canvas_rect;
  if (result->crop.empty()) return "no image contributed a pixel to the panorama";
  return EmitRows(canvas, pixels, mask, result->crop, options.output_rows, sink,
                  &result->timings.output);
}

// The rectangle of canvas level k of a rectangle on the 2^k grid (sizes halve rounding up).
cv::Rect LevelRect(const cv::Rect& rect, int k) {
  const int unit = 1 << k;
  return cv::Rect(rect.x >> k, rect.y >> k, (rect.width + unit - 1) >> k,
                  (rect.height + unit - 1) >> k);
}

// An image part's Gaussian level `detail` over its whole region, gathered from the strips.
struct CoarsePart {
  cv::Rect rect;            // Level-detail canvas pixels.
  cv::Mat pixels, weights;  // CV_32FC3, CV_32F.
  cv::Mat known;            // CV_8U: 255 where a strip wrote.
};

// Rounds v down to a multiple of unit (unit > 0, any sign of v).
int FloorTo(int v, int unit) { return static_cast<int>(std::floor(double(v) / unit)) * unit; }

// The full-resolution pieces of a canvas composed in strips, warped once with gains and seams
// applied and kept in a scratch file in blocks of kBlockColumns canvas columns (half float colour,
// mask, seam: 8 bytes per pixel), which each strip reads back. With a wrap width, reads also see
// every block moved right by it (the copies beyond a full 360 canvas' right edge).
class WarpStore {
 public:
  static constexpr int kBlockColumns = 128;

  WarpStore(ScratchFile* file, int sources, int wrap_width)
      : file_(file), blocks_(sources), shifts_{0} {
    if (wrap_width > 0) shifts_.push_back(wrap_width);
  }

  // Stores piece (its source set) and its seam; false on a write error (file's Error()).
  bool Add(const WarpedImage& piece, const cv::Mat& seam) {
    for (int x = FloorTo(piece.corner.x, kBlockColumns); x < piece.Roi().br().x;
         x += kBlockColumns) {
      const cv::Rect local =
          (cv::Rect(x, piece.corner.y, kBlockColumns, piece.pixels.rows) & piece.Roi()) -
          piece.corner;
      const cv::Rect used = cv::boundingRect(piece.mask(local)) + local.tl();
      if (used.empty()) continue;
      Block block;
      block.rect = used + piece.corner;
      cv::Mat half;
      piece.pixels(used).convertTo(half, CV_16FC3);
      block.pixels = file_->Append(half);
      block.mask = file_->Append(piece.mask(used));
      block.seam = file_->Append(seam(used));
      if (block.pixels < 0 || block.mask < 0 || block.seam < 0) return false;
      blocks_[piece.source].push_back(block);
    }
    return true;
  }

  bool Meets(int source, const cv::Rect& window) const {
    for (const Block& block : blocks_[source]) {
      for (const int shift : shifts_) {
        if (!(Moved(block, shift) & window).empty()) return true;
      }
    }
    return false;
  }

  // The source's pixels inside window (canvas px) as one piece (source set) and its seam,
  // cropped to the mask's bounding box; empty pixels when there are none. false on a read error.
  bool Read(int source, const cv::Rect& window, WarpedImage* piece, cv::Mat* seam) const {
    cv::Rect box;
    for (const Block& block : blocks_[source]) {
      for (const int shift : shifts_) box |= Moved(block, shift) & window;
    }
    *piece = WarpedImage();
    piece->source = source;
    if (box.empty()) return true;
    piece->corner = box.tl();
    piece->pixels = cv::Mat::zeros(box.size(), CV_32FC3);
    piece->mask = cv::Mat::zeros(box.size(), CV_8U);
    *seam = cv::Mat::zeros(box.size(), CV_8U);
    for (const Block& block : blocks_[source]) {
      for (const int shift : shifts_) {
        const cv::Rect moved = Moved(block, shift), part = moved & window;
        if (part.empty()) continue;
        cv::Mat half(moved.size(), CV_16FC3), mask(moved.size(), CV_8U), owned(moved.size(), CV_8U);
        if (!file_->Read(block.pixels, &half) || !file_->Read(block.mask, &mask) ||
            !file_->Read(block.seam, &owned)) {
          return false;
        }
        const cv::Rect from = part - moved.tl(), to = part - box.tl();
        half(from).convertTo(piece->pixels(to), CV_32FC3);
        mask(from).copyTo(piece->mask(to));
        owned(from).copyTo((*seam)(to));
      }
    }
    const cv::Rect used = cv::boundingRect(piece->mask);
    if (used.size() != box.size()) {
      piece->corner += used.tl();
      piece->pixels = piece->pixels(used).clone();
      piece->mask = piece->mask(used).clone();
      *seam = (*seam)(used).clone();
    }
    return true;
  }

 private:
  struct Block {
    cv::Rect rect;                           // Canvas px.
    int64_t pixels = 0, mask = 0, seam = 0;  // Offsets in the file.
  };
  static cv::Rect Moved(const Block& block, int shift) { return block.rect + cv::Point(shift, 0); }

  ScratchFile* file_;
  std::vector<std::vector<Block>> blocks_;  // Per source.
  std::vector<int> shifts_;                 // Column offsets a block is seen at.
};

// Footprint parts on a full 360 canvas extended to blend_rect (width columns and copies of the
// first ones): each part, its copy moved right by width where that lands inside, joined to the
// part that ends at the canvas' right edge (the image continues there).
std::vector<cv::Rect> FoldedParts(const std::vector<cv::Rect>& parts, int width,
                                  const cv::Rect& blend_rect) {
  std::vector<cv::Rect> folded = parts;
  for (const cv::Rect& part : parts) {
    const cv::Rect copy = (part + cv::Point(width, 0)) & blend_rect;
    if (copy.empty()) continue;
    const auto right = std::find_if(folded.begin(), folded.end(), [&](const cv::Rect& r) {
      return r.br().x == width && copy.x == width;
    });
    if (right != folded.end()) {
      *right |= copy;
    } else {
      folded.push_back(copy);
    }
  }
  return folded;
}

// An image decoded in linear light at the scale the canvas samples it at (or an error).
struct Decoded {
  io::IoStatus status = io::IoStatus::Ok();
  io::LoadedImage image;
};
Decoded DecodeForCanvas(const ComposeImage& image, const Canvas& canvas) {
  Decoded decoded;
  const double scale = std::min(1.0, 2.0 * canvas.pixels_per_radian / image.camera.focal_px);
  decoded.status = LoadLinear(image.path, scale, &decoded.image);
  return decoded;
}

// Multiband in strips of columns (see compose.h).
std::string ComposeStrips(const std::vector<ComposeImage>& images, const ComposeOptions& options,
                          const LowResolution& low, const RowSink& sink, ComposeResult* result) {
  const Canvas& canvas = result->canvas;
  const cv::Rect canvas_rect(0, 0, canvas.width, canvas.height);
  const int n = static_cast<int>(images.size());
  const int levels = result->levels;
  const int detail = std::min(levels, kMaxDetailLevels);
  const int unit = 1 << detail, margin = kMarginUnits * unit;
  const int columns = static_cast<int>(options.strip_megapixels * 1e6 / canvas.height);
  const int width = std::max(unit, (columns - 2 * margin) / unit * unit);
  // A full 360 canvas is blended over `fold` more columns, copies of its first ones (the images
  // there moved right by the canvas width), so that the seam at +-180 degrees lies inside the
  // blend; the panorama's first fold / 2 columns then come from the copy, as far from where the
  // blend stops as all the other columns.
  const int fold =
      canvas.full_360 ? std::min(canvas.width, 2 * (kMarginUnits << levels)) / 2 * 2 : 0;
  const cv::Rect blend_rect(0, 0, canvas.width + fold, canvas.height);
  std::vector<cv::Rect> strips;
  for (int x = 0; x < blend_rect.width; x += width) {
    strips.emplace_back(x, 0, std::min(width, blend_rect.width - x), canvas.height);
  }
  result->strips = static_cast<int>(strips.size());
  auto extended = [&](const cv::Rect& strip) {
    return cv::Rect(strip.x - margin, 0, strip.width + 2 * margin, canvas.height) & blend_rect;
  };

  // Each image's footprint parts (two across the edge of a full 360 canvas).
  std::vector<std::vector<cv::Rect>> parts(n);
  std::vector<std::vector<CoarsePart>> coarse(n);
  for (int i = 0; i < n; ++i) {
    parts[i] = FootprintRois(images[i].camera, canvas);
    if (fold > 0) parts[i] = FoldedParts(parts[i], canvas.width, blend_rect);
    for (const cv::Rect& part : parts[i]) {
      CoarsePart c;
      c.rect = LevelRect(blend::MultiBandRegion(part, levels) & blend_rect, detail);
      coarse[i].push_back(c);
    }
  }

  // Every image warped once, a few columns at a time (bounded memory), into the scratch file;
  // the next image decodes while this one warps.
  ScratchFile file(options.scratch_directory);
  if (!file.Error().empty()) return file.Error();
  WarpStore store(&file, n, fold > 0 ? canvas.width : 0);
  constexpr int kWarpColumns = 4 * WarpStore::kBlockColumns;
  double warp_s = 0, blend_s = 0;
  {
    Timer timer(&warp_s);
    if (options.progress) options.progress("warp", 0, n);
    std::future<Decoded> next =
        std::async(std::launch::async, DecodeForCanvas, std::cref(images[0]), std::cref(canvas));
    for (int i = 0; i < n; ++i) {
      Decoded decoded = next.get();
      if (!decoded.status.ok) return decoded.status.error;
      if (i + 1 < n) {
        next = std::async(std::launch::async, DecodeForCanvas, std::cref(images[i + 1]),
                          std::cref(canvas));
      }
      const SourceWarper warper(decoded.image.pixels, decoded.image.scale, images[i].camera, canvas,
                                options.warp);
      for (const cv::Rect& roi : warper.Rois()) {
        for (int x = roi.x; x < roi.br().x; x += kWarpColumns) {
          for (WarpedImage& piece : warper.Warp(cv::Rect(x, roi.y, kWarpColumns, roi.height))) {
            piece.source = i;
            const cv::Mat seam = PrepareSeam(low, options.exposure, &piece);
            if (!store.Add(piece, seam)) return file.Error();
          }
        }
      }
      if (options.progress) options.progress("warp", i + 1, n);
    }
  }

  // Per strip: the fine bands of the images that meet it; its interior goes to the scratch file
  // (half float) and the mask, which --crop needs whole, stays.
  std::vector<int64_t> detail_offsets(strips.size());
  cv::Mat mask_store(canvas.height, blend_rect.width, CV_8U);
  blend::MultiBandOptions detail_options;
  detail_options.levels = levels;
  detail_options.detail_levels = detail;
  if (options.progress) options.progress("blend", 0, static_cast<int>(strips.size()));
  for (int s = 0; s < static_cast<int>(strips.size()); ++s) {
    Timer timer(&blend_s);
    const cv::Rect strip = strips[s], tile = extended(strip);
    blend::MultiBandBlender blender(tile, detail_options);
    const cv::Rect interior = LevelRect(strip, detail);
    for (int i = 0; i < n; ++i) {
      if (!store.Meets(i, tile)) continue;
      WarpedImage piece;
      cv::Mat seam;
      if (!store.Read(i, tile, &piece, &seam)) return file.Error();
      if (piece.pixels.empty()) continue;
      int best = 0;
      for (size_t p = 1; p < parts[i].size(); ++p) {
        if ((parts[i][p] & piece.Roi()).area() > (parts[i][best] & piece.Roi()).area()) {
          best = static_cast<int>(p);
        }
      }
      blend::MultiBandResidual residual;
      blender.Feed(piece.pixels, piece.mask, seam, piece.corner, parts[i][best] | piece.Roi(),
                   &residual);
      CoarsePart& c = coarse[i][best];
      const cv::Rect kept = cv::Rect(residual.corner, residual.pixels.size()) & interior & c.rect;
      if (residual.pixels.empty() || kept.empty()) continue;
      if (c.pixels.empty()) {
        c.pixels = cv::Mat::zeros(c.rect.size(), CV_32FC3);
        c.weights = cv::Mat::zeros(c.rect.size(), CV_32F);
        c.known = cv::Mat::zeros(c.rect.size(), CV_8U);
      }
      residual.pixels(kept - residual.corner).copyTo(c.pixels(kept - c.rect.tl()));
      residual.weights(kept - residual.corner).copyTo(c.weights(kept - c.rect.tl()));
      c.known(kept - c.rect.tl()).setTo(255);
    }
    cv::Mat pixels, mask;
    blender.Collapse(cv::Mat(), &pixels, &mask);
    const cv::Rect inside = strip - tile.tl();
    cv::Mat half;
    pixels(inside).convertTo(half, CV_16FC3);
    detail_offsets[s] = file.Append(half);
    if (detail_offsets[s] < 0) return file.Error();
    mask(inside).copyTo(mask_store(strip));
    if (options.progress) options.progress("blend", s + 1, static_cast<int>(strips.size()));
  }

  // The coarse bands over the whole canvas at 2^-detail scale.
  cv::Mat top;
  if (detail < levels) {
    Timer timer(&blend_s);
    blend::MultiBandOptions coarse_options;
    coarse_options.levels = levels - detail;
    blend::MultiBandBlender blender(LevelRect(blend_rect, detail), coarse_options);
    for (std::vector<CoarsePart>& image_parts : coarse) {
      for (CoarsePart& c : image_parts) {
        if (!c.pixels.empty()) blender.FeedFilled(c.pixels, c.weights, c.known, c.rect.tl());
        c = CoarsePart();
      }
    }
    cv::Mat unused;
    blender.Collapse(cv::Mat(), &top, &unused);
  }
  result->timings.full_resolution = warp_s;
  result->timings.blend = blend_s;

  // The fold: the first columns from their copies.
  const cv::Range folded(canvas.width, canvas.width + fold / 2);
  if (fold > 0) mask_store.colRange(folded).copyTo(mask_store.colRange(0, fold / 2));
  const cv::Mat mask_canvas = mask_store.colRange(0, canvas.width);
  result->crop = options.crop ? LargestValidRectangle(mask_canvas) : canvas_rect;
  const cv::Rect& crop = result->crop;
  if (crop.empty()) return "no image contributed a pixel to the panorama";
  for (int y = 0; y < crop.height; y += options.output_rows) {
    const cv::Range rows(crop.y + y, std::min(crop.br().y, crop.y + y + options.output_rows));
    cv::Mat blended(rows.size(), blend_rect.width, CV_32FC3), pixels;
    {
      Timer timer(&result->timings.blend);
      for (size_t s = 0; s < strips.size(); ++s) {
        // A strip's interior is stored row after row: these rows are one run of it.
        cv::Mat half(rows.size(), strips[s].width, CV_16FC3);
        const int64_t row_bytes = static_cast<int64_t>(strips[s].width) * half.elemSize();
        if (!file.Read(detail_offsets[s] + rows.start * row_bytes, &half)) return file.Error();
        half.convertTo(blended.colRange(strips[s].x, strips[s].br().x), CV_32FC3);
      }
      if (!top.empty()) blend::AddExpanded(top, detail, blend_rect.size(), rows, &blended);
      if (fold > 0) blended.colRange(folded).copyTo(blended.colRange(0, fold / 2));
      pixels = blended.colRange(0, canvas.width);
      blend::FinishCanvas(mask_canvas.rowRange(rows), &pixels);
    }
    Timer timer(&result->timings.output);
    const cv::Rect part(crop.x, 0, crop.width, rows.size());
    ComposedRows out{&canvas, crop, y, pixels(part), mask_canvas.rowRange(rows)(part)};
    if (std::string e = sink(out); !e.empty()) return e;
  }
  return "";
}

}  // namespace

const char* BlendMethodName(BlendMethod method) {
  switch (method) {
    case BlendMethod::kMultiBand:
      return "multiband";
    case BlendMethod::kFeather:
      return "feather";
    case BlendMethod::kNone:
      return "none";
  }
  return "";
}

bool ParseBlendMethod(const std::string& name, BlendMethod* method) {
  for (BlendMethod m : {BlendMethod::kMultiBand, BlendMethod::kFeather, BlendMethod::kNone}) {
    if (name == BlendMethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

std::string ComposeOptions::Check() const {
  if (std::string e = canvas.Check(); !e.empty()) return e;
  if (std::string e = seams.Check(); !e.empty()) return e;
  if (std::string e = gains.Check(); !e.empty()) return e;
  if (std::string e = warp.Check(); !e.empty()) return e;
  if (!(low_resolution_megapixels > 0.01)) return "low_resolution_megapixels must exceed 0.01";
  if (!(whole_canvas_megapixels >= 0)) return "whole_canvas_megapixels must be >= 0";
  if (!(strip_megapixels > 0)) return "strip_megapixels must be > 0";
  if (output_rows < 1) return "output_rows must be >= 1";
  return "";
}

ComposeResult ComposePanorama(const std::vector<ComposeImage>& images,
                              const ComposeOptions& options, const RowSink& sink) {
  ComposeResult result;
  const int n = static_cast<int>(images.size());
  std::vector<camera::Camera> cameras;
  for (const ComposeImage& image : images) cameras.push_back(image.camera);
  result.canvas = ChooseCanvas(cameras, options.canvas);
  const Canvas& canvas = result.canvas;
  if (canvas.width <= 0 || canvas.height <= 0) {
    result.error = "no canvas: the cameras see nothing the projection can show";
    return result;
  }

  // Low resolution: every image warped once onto a canvas of about 1 MP, for gains and seams.
  auto t = Clock::now();
  const double factor =
      std::min(1.0, std::sqrt(options.low_resolution_megapixels * 1e6 /
                              (static_cast<double>(canvas.width) * canvas.height)));
  const Canvas low = ScaleCanvas(canvas, factor);
  std::vector<WarpedImage> low_pieces;
  for (int i = 0; i < n; ++i) {
    // Load near the size the low canvas samples the image at; the warp filters the rest.
    const double scale = 2.0 * low.pixels_per_radian / images[i].camera.focal_px;
    io::LoadedImage loaded;
    if (const io::IoStatus s = LoadLinear(images[i].path, scale, &loaded); !s.ok) {
      result.error = s.error;
      return result;
    }
    for (WarpedImage& piece :
         WarpImage(loaded.pixels, loaded.scale, images[i].camera, low, options.warp)) {
      piece.source = i;
      low_pieces.push_back(std::move(piece));
    }
  }
  result.timings.low_resolution = SecondsSince(t);

  t = Clock::now();
  if (options.progress) options.progress("exposure", 0, 1);
  LowResolution low_result;
  Gains& gains = low_result.gains;
  gains.per_image.assign(n, Eigen::Vector3d::Ones());
  if (options.exposure) {
    gains = ComputeGains(low_pieces, n, options.gains);
    for (size_t k = 0; k < low_pieces.size(); ++k)
      ApplyGains(gains, static_cast<int>(k), &low_pieces[k]);
  }
  result.gains = gains.per_image;
  result.timings.exposure = SecondsSince(t);
  if (options.progress) options.progress("exposure", 1, 1);

  t = Clock::now();
  if (options.progress) options.progress("seams", 0, 1);
  SeamOptions seam_options = options.seams;
  seam_options.wrap_width_px = low.full_360 ? low.width : 0;
  const std::vector<cv::Mat> seams = FindSeams(low_pieces, seam_options);
  low_result.seam_masks = SourceSeamMasks(low_pieces, seams, n, cv::Size(low.width, low.height));
  low_result.factor = static_cast<double>(low.width) / canvas.width;
  result.levels = blend::MultiBandLevels(MedianOverlapWidth(low_pieces) / low_result.factor);
  // Each low-resolution piece's rectangle at full resolution (x = (x_low + 0.5) / f - 0.5).
  low_result.pieces.resize(n);
  for (size_t k = 0; k < low_pieces.size(); ++k) {
    const cv::Rect r = low_pieces[k].Roi();
    const double f = low_result.factor;
    const cv::Point tl(static_cast<int>(std::lround((r.x + 0.5) / f - 0.5)),
                       static_cast<int>(std::lround((r.y + 0.5) / f - 0.5)));
    const cv::Point br(static_cast<int>(std::lround((r.br().x + 0.5) / f - 0.5)),
                       static_cast<int>(std::lround((r.br().y + 0.5) / f - 0.5)));
    low_result.pieces[low_pieces[k].source].push_back({static_cast<int>(k), cv::Rect(tl, br)});
  }
  low_pieces.clear();
  result.timings.seams = SecondsSince(t);
  if (options.progress) options.progress("seams", 1, 1);

  const bool whole =
      options.blend != BlendMethod::kMultiBand ||
      static_cast<double>(canvas.width) * canvas.height <= options.whole_canvas_megapixels * 1e6;
  result.error = whole ? ComposeWhole(images, options, low_result, sink, &result)
                       : ComposeStrips(images, options, low_result, sink, &result);
  return result;
}

ComposeResult ComposePanorama(const std::vector<ComposeImage>& images,
                              const ComposeOptions& options) {
  cv::Mat pixels, mask;
  ComposeResult result = ComposePanorama(images, options, [&](const ComposedRows& rows) {
    if (pixels.empty()) {
      pixels.create(rows.crop.size(), CV_32FC3);
      mask.create(rows.crop.size(), CV_8U);
    }
    const cv::Rect part(0, rows.first_row, rows.crop.width, rows.pixels.rows);
    rows.pixels.copyTo(pixels(part));
    rows.mask.copyTo(mask(part));
    return std::string();
  });
  if (result.error.empty()) {
    result.pixels = pixels;
    result.mask = mask;
  }
  return result;
}

}  // namespace plumb::compose
