#include "lib/pipeline/inputs.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <thread>

#include "lib/timing.h"

namespace plumb::pipeline {
namespace {

namespace fs = std::filesystem;

// (path, name) of every image the arguments name, in order; errors name the argument.
io::IoStatus ListImages(const std::vector<fs::path>& args,
                        std::vector<std::pair<fs::path, std::string>>* files) {
  for (const fs::path& arg : args) {
    std::error_code ec;
    if (fs::is_directory(arg, ec)) {
      std::vector<fs::path> found;
      for (const fs::directory_entry& entry : fs::directory_iterator(arg, ec)) {
        std::error_code entry_ec;  // An entry that cannot be inspected is not an image.
        if (entry.is_regular_file(entry_ec) && IsImageFile(entry.path())) {
          found.push_back(entry.path());
        }
      }
      if (ec)
        return io::IoStatus::Error(arg.string() + ": cannot list the folder: " + ec.message());
      if (found.empty()) return io::IoStatus::Error(arg.string() + ": no images in the folder");
      std::sort(found.begin(), found.end());
      for (const fs::path& p : found) files->emplace_back(p, p.filename().string());
    } else if (fs::exists(arg, ec)) {
      if (!IsImageFile(arg)) {
        return io::IoStatus::Error(arg.string() +
                                   ": not an image (expected .jpg, .png, .tif, .exr, .heic)");
      }
      files->emplace_back(arg, arg.string());
    } else {
      return io::IoStatus::Error(arg.string() + ": no such file or folder");
    }
  }
  return io::IoStatus::Ok();
}

// What the one open of an image gives: its header and metadata, its features, or why not.
struct ImageRead {
  io::ImageInfo info;
  io::ImageMetadata metadata;
  features::ImageFeatures features;
  std::string error;  // Not empty: the image is unreadable.
  double load_s = 0, features_s = 0;
};

void ReadImage(const fs::path& path, const features::ExtractOptions& single,
               const io::LoadOptions& load, ImageRead* read) {
  const auto start = Clock::now();
  io::OpenedImage opened;
  io::LoadedImage image;
  io::IoStatus s = io::OpenImage(path, &opened);
  if (s.ok) s = io::ReadImageMetadata(opened, io::MetadataOptions(), &read->metadata);
  if (s.ok) s = io::LoadImage(&opened, load, &image);
  read->load_s = SecondsSince(start);
  if (!s.ok) {
    read->error = s.error;
    return;
  }
  read->info = image.info;
  const auto loaded = Clock::now();
  features::ImageFeatures f = features::ExtractImage(image.pixels, single);
  // The extractor speaks pixels of its input; the pipeline speaks full resolution.
  f.width = image.info.width;
  f.height = image.info.height;
  const double to_full = 1.0 / image.scale;
  for (Eigen::Vector2d& p : f.keypoints_px) {
    p = (p + Eigen::Vector2d(0.5, 0.5)) * to_full - Eigen::Vector2d(0.5, 0.5);
  }
  for (float& scale : f.scales_px) scale = static_cast<float>(scale * to_full);
  read->features = std::move(f);
  read->features_s = SecondsSince(loaded);
}

// Gravity by precedence (the sidecar or CSV row already in input->gravity, else metadata), the
// known focal, and the warnings.
void Resolve(const io::ImageMetadata& metadata, InputImage* input) {
  for (const std::string& note : metadata.notes)
    input->warnings.push_back(input->name + ": " + note);
  if (input->gravity) {
    input->gravity_kind = "sidecar";
  } else if (metadata.gravity_in_stored_camera) {
    io::GravityReading reading;
    reading.gravity_in_camera = io::OrientationDisplayFromStored(metadata.sensor_orientation) *
                                *metadata.gravity_in_stored_camera;
    reading.sigma_deg = metadata.gravity_sigma_deg;
    reading.source = metadata.gravity_source;
    input->gravity = reading;
    input->gravity_kind = "xmp";
  } else {
    input->warnings.push_back(input->name +
                              ": no gravity (no sidecar, no gravity.csv row, no orientation "
                              "metadata): aligned without gravity");
  }

  const auto* sidecar = input->gravity_kind == "sidecar" ? &*input->gravity : nullptr;
  if (sidecar && sidecar->focal_px) {
    input->known_focal_px = *sidecar->focal_px;
    input->focal_source = "sidecar";
  } else if (sidecar && sidecar->focal_35mm) {
    input->known_focal_px =
        io::FocalPxFrom35mm(*sidecar->focal_35mm, input->info.width, input->info.height);
    input->focal_source = "sidecar";
  } else if (metadata.focal_px) {
    input->known_focal_px = *metadata.focal_px;  // Rotation-invariant: no orientation to apply.
    input->focal_source = metadata.focal_source;
  }
}

}  // namespace

bool IsImageFile(const fs::path& path) {
  const std::string ext = io::LowerExtension(path);
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff" ||
         ext == ".exr" || ext == ".heic" || ext == ".heif";
}

std::string LoadInputsOptions::Check() const {
  if (std::string e = features.Check(); !e.empty()) return e;
  if (min_images < 0) return "min_images must be >= 0";
  return "";
}

io::IoStatus LoadInputs(const std::vector<fs::path>& args, const LoadInputsOptions& options,
                        LoadedInputs* out) {
  *out = LoadedInputs();
  std::vector<std::pair<fs::path, std::string>> files;
  if (const io::IoStatus s = ListImages(args, &files); !s.ok) return s;

  // Sidecars and each folder's gravity.csv first: text files, read once, before any decoding.
  const int n = static_cast<int>(files.size());
  std::vector<InputImage> inputs(n);
  std::map<fs::path, io::GravityTable> csv_by_folder;
  for (int i = 0; i < n; ++i) {
    const fs::path& path = files[i].first;
    inputs[i].path = path;
    inputs[i].name = files[i].second;
    auto it = csv_by_folder.find(path.parent_path());
    if (it == csv_by_folder.end()) {
      io::GravityTable table;
      if (const io::IoStatus s = io::ReadGravityCsv(path.parent_path() / "gravity.csv", &table);
          !s.ok)
        return s;
      it = csv_by_folder.emplace(path.parent_path(), std::move(table)).first;
    }
    if (const io::IoStatus s = io::ReadGravitySidecar(path, &inputs[i].gravity); !s.ok) return s;
    if (!inputs[i].gravity) {
      if (const auto row = it->second.by_file.find(path.filename().string());
          row != it->second.by_file.end()) {
        inputs[i].gravity = row->second;
      }
    }
  }

  // Then each image opened once by one worker; workers claim images in order, fill their own slot.
  int workers = options.features.threads > 0
                    ? options.features.threads
                    : static_cast<int>(std::thread::hardware_concurrency());
  workers = std::clamp(workers, 1, std::max(n, 1));
  features::ExtractOptions single = options.features;
  single.threads = 1;
  io::LoadOptions load;
  load.max_dimension = options.features.max_dimension;
  std::vector<ImageRead> reads(n);
  std::atomic<int> next{0}, done{0};
  std::atomic<bool> stop{false};  // strict and an image failed: claim no more.
  if (options.progress) options.progress("features", 0, n);
  auto work = [&]() {
    for (int i = next++; i < n && !stop; i = next++) {
      ReadImage(inputs[i].path, single, load, &reads[i]);
      if (options.strict && !reads[i].error.empty()) stop = true;
      if (options.progress) options.progress("features", ++done, n);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();

  // Every image before a failed one was claimed earlier and finished: the first error in input
  // order is the same for any number of workers.
  for (int i = 0; i < n; ++i) {
    ImageRead& read = reads[i];
    if (!read.error.empty()) {
      if (options.strict) return io::IoStatus::Error(read.error);
      out->skipped.push_back({inputs[i].path, inputs[i].name, read.error});
      continue;
    }
    out->load_s += read.load_s / workers;
    out->features_s += read.features_s / workers;
    inputs[i].info = read.info;
    Resolve(read.metadata, &inputs[i]);
    out->inputs.push_back(std::move(inputs[i]));
    out->features.push_back(std::move(read.features));
  }
  if (static_cast<int>(out->inputs.size()) < options.min_images) {
    std::string message = "need at least " + std::to_string(options.min_images) +
                          " readable images, got " + std::to_string(out->inputs.size());
    for (const SkippedInput& s : out->skipped) message += "; skipped " + s.reason;
    return io::IoStatus::Error(message);
  }
  return io::IoStatus::Ok();
}

}  // namespace plumb::pipeline
