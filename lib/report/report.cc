#include "lib/report/report.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "lib/io/atomic_file.h"
#include "lib/io/ground_truth.h"
#include "lib/io/json_text.h"

namespace plumb::report {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace {

// A report's image entry has exactly the fields of a ground-truth image entry (CONVENTIONS), so
// lib/io/ground_truth writes and reads them: one implementation of that layout.
io::GroundTruthImage TruthImage(const ReportImage& image) {
  return io::GroundTruthImageFromCamera(image.camera, image.file, image.gravity);
}

ReportImage FromTruth(io::GroundTruthImage truth) {
  ReportImage image;
  image.file = std::move(truth.file);
  image.camera.width = truth.width;
  image.camera.height = truth.height;
  image.camera.focal_px = truth.focal_px;
  image.camera.principal_point = truth.principal_point;
  image.camera.lambda = truth.lambda;
  image.camera.distortion_scale_px = truth.distortion_scale_px;
  image.camera.R_world_from_camera = truth.R_world_from_camera;
  image.gravity = std::move(truth.gravity);
  return image;
}

bool KnownGravity(const std::string& gravity) {
  return gravity == "sidecar" || gravity == "xmp" || gravity == "none";
}

ordered_json ImagesJson(const std::vector<ReportImage>& images) {
  io::GroundTruth truth;
  for (const ReportImage& image : images) truth.images.push_back(TruthImage(image));
  ordered_json out = ordered_json::parse(io::GroundTruthToJson(truth))["images"];
  for (size_t i = 0; i < images.size(); ++i) {
    if (!images[i].gravity_rejected.empty())
      out[i]["gravity_rejected"] = images[i].gravity_rejected;
  }
  return out;
}

ordered_json BundleJson(const alignment::BundleSummary& bundle) {
  return {{"success", bundle.success},
          {"initial_rms_px", bundle.initial_rms_px},
          {"final_rms_px", bundle.final_rms_px},
          {"iterations", bundle.iterations},
          {"solves", bundle.solves},
          {"observations", bundle.observations},
          {"outliers_removed", bundle.outliers_removed},
          {"termination", bundle.termination},
          {"time_s", bundle.time_s}};
}

// The path of the first number below value that is not finite (JSON has no NaN or infinity; the
// writer turns them into null), or "".
std::string NonFinite(const ordered_json& value, const std::string& where) {
  if (value.is_null() || (value.is_number_float() && !std::isfinite(value.get<double>()))) {
    return where;
  }
  if (value.is_array()) {
    for (size_t i = 0; i < value.size(); ++i) {
      if (std::string bad = NonFinite(value[i], where + "[" + std::to_string(i) + "]");
          !bad.empty()) {
        return bad;
      }
    }
  }
  if (value.is_object()) {
    for (const auto& item : value.items()) {
      if (std::string bad = NonFinite(item.value(), where + "." + item.key()); !bad.empty()) {
        return bad;
      }
    }
  }
  return "";
}

std::string ReportText(const Report& report, std::string* error) {
  ordered_json root;
  root["version"] = 1;
  ordered_json panoramas = ordered_json::array();
  for (size_t p = 0; p < report.panoramas.size(); ++p) {
    const ReportPanorama& panorama = report.panoramas[p];
    for (size_t i = 0; i < panorama.images.size(); ++i) {
      if (!KnownGravity(panorama.images[i].gravity)) {
        *error = "panoramas[" + std::to_string(p) + "].images[" + std::to_string(i) +
                 "].gravity: \"" + panorama.images[i].gravity +
                 "\" is not \"sidecar\", \"xmp\" or \"none\"";
        return "";
      }
    }
    panoramas.push_back({{"images", ImagesJson(panorama.images)},
                         {"output", panorama.output},
                         {"projection", panorama.projection},
                         {"used_gravity", panorama.used_gravity},
                         {"bundle", BundleJson(panorama.bundle)}});
  }
  root["panoramas"] = std::move(panoramas);
  ordered_json unregistered = ordered_json::array();
  ordered_json reasons = ordered_json::array();
  for (const ReportUnregistered& image : report.unregistered) {
    unregistered.push_back(image.file);
    reasons.push_back({{"file", image.file}, {"reason", image.reason}});
  }
  root["unregistered"] = std::move(unregistered);
  root["unregistered_reasons"] = std::move(reasons);
  const Timings& t = report.timings_s;
  root["timings_s"] = {{"load", t.load},
                       {"features", t.features},
                       {"match", t.match},
                       {"pairwise", t.pairwise},
                       {"bundle", t.bundle},
                       {"compose", t.compose},
                       {"total", t.total},
                       {"compose_low_resolution", t.compose_low_resolution},
                       {"compose_exposure", t.compose_exposure},
                       {"compose_seams", t.compose_seams},
                       {"compose_warp", t.compose_warp},
                       {"compose_blend", t.compose_blend},
                       {"compose_output", t.compose_output}};
  if (const std::string bad = NonFinite(root, "report"); !bad.empty()) {
    *error = bad.substr(std::string("report.").size()) + ": not a finite number";
    return "";
  }
  return io::PrettyJson(root) + "\n";
}

// Readers of one field that leave a message naming the file and the key ("" = the top level).
class Fields {
 public:
  explicit Fields(std::string source) : source_(std::move(source)) {}
  io::IoStatus Status() const { return io::IoStatus::Error(error_); }
  io::IoStatus Error(const std::string& where, const std::string& what) {
    Fail(where, what);
    return Status();
  }

  bool Fail(const std::string& where, const std::string& what) {
    error_ = source_ + ": " + (where.empty() ? "" : where + ": ") + what;
    return false;
  }
  bool FailWith(std::string message) {
    error_ = std::move(message);
    return false;
  }
  // The member key of object, which where names.
  const json* Member(const json& object, const std::string& where, const char* key) {
    if (!object.is_object()) {
      Fail(where, "expected an object");
      return nullptr;
    }
    const auto it = object.find(key);
    if (it == object.end()) {
      Fail(where, std::string("missing \"") + key + "\"");
      return nullptr;
    }
    return &*it;
  }
  bool Number(const json& v, const std::string& where, double* out) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) {
      return Fail(where, "expected a finite number, got " + v.dump());
    }
    *out = v.get<double>();
    return true;
  }
  bool Integer(const json& v, const std::string& where, int* out) {
    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > 1 << 30) {
      return Fail(where, "expected a non-negative integer, got " + v.dump());
    }
    *out = v.get<int>();
    return true;
  }
  bool String(const json& v, const std::string& where, std::string* out) {
    if (!v.is_string()) return Fail(where, "expected a string, got " + v.dump());
    *out = v.get<std::string>();
    return true;
  }
  bool Bool(const json& v, const std::string& where, bool* out) {
    if (!v.is_boolean()) return Fail(where, "expected true or false, got " + v.dump());
    *out = v.get<bool>();
    return true;
  }
  // A required member read by read.
  template <typename T>
  bool Required(const json& object, const std::string& where, const char* key, T* out,
                bool (Fields::*read)(const json&, const std::string&, T*)) {
    const json* value = Member(object, where, key);
    return value != nullptr && (this->*read)(*value, Join(where, key), out);
  }
  // An optional member: absent is fine, present must be well formed.
  template <typename T>
  bool Optional(const json& object, const std::string& where, const char* key, T* out,
                bool (Fields::*read)(const json&, const std::string&, T*)) {
    const auto it = object.find(key);
    return it == object.end() || (this->*read)(*it, Join(where, key), out);
  }
  static std::string Join(const std::string& where, const char* key) {
    return where.empty() ? key : where + "." + key;
  }

 private:
  std::string source_;
  std::string error_;
};

bool ReadBundle(const json& v, const std::string& where, Fields* read,
                alignment::BundleSummary* bundle) {
  if (!v.is_object()) return read->Fail(where, "expected an object");
  return read->Optional(v, where, "success", &bundle->success, &Fields::Bool) &&
         read->Optional(v, where, "initial_rms_px", &bundle->initial_rms_px, &Fields::Number) &&
         read->Optional(v, where, "final_rms_px", &bundle->final_rms_px, &Fields::Number) &&
         read->Optional(v, where, "iterations", &bundle->iterations, &Fields::Integer) &&
         read->Optional(v, where, "solves", &bundle->solves, &Fields::Integer) &&
         read->Optional(v, where, "observations", &bundle->observations, &Fields::Integer) &&
         read->Optional(v, where, "outliers_removed", &bundle->outliers_removed,
                        &Fields::Integer) &&
         read->Optional(v, where, "termination", &bundle->termination, &Fields::String) &&
         read->Optional(v, where, "time_s", &bundle->time_s, &Fields::Number);
}

bool ReadPanorama(const json& v, const std::string& source, const std::string& where, Fields* read,
                  ReportPanorama* panorama) {
  const json* images = read->Member(v, where, "images");
  if (images == nullptr) return false;
  if (!images->is_array()) return read->Fail(where + ".images", "expected an array");
  // The entries through the ground-truth reader (messages: "FILE: panoramas[p]: images[i]...").
  io::GroundTruth truth;
  const io::IoStatus status = io::GroundTruthFromJson(
      json{{"version", 1}, {"images", *images}}.dump(), source + ": " + where, &truth);
  if (!status.ok) return read->FailWith(status.error);
  for (size_t i = 0; i < images->size(); ++i) {
    const std::string entry = where + ".images[" + std::to_string(i) + "]";
    const json* gravity = read->Member((*images)[i], entry, "gravity");
    if (gravity == nullptr) return false;
    if (!gravity->is_string() || !KnownGravity(gravity->get<std::string>())) {
      return read->Fail(entry + ".gravity",
                        "expected \"sidecar\", \"xmp\" or \"none\", got " + gravity->dump());
    }
    panorama->images.push_back(FromTruth(std::move(truth.images[i])));
    if (!read->Optional((*images)[i], entry, "gravity_rejected",
                        &panorama->images.back().gravity_rejected, &Fields::String)) {
      return false;
    }
  }
  const auto bundle = v.find("bundle");
  return read->Required(v, where, "output", &panorama->output, &Fields::String) &&
         read->Required(v, where, "projection", &panorama->projection, &Fields::String) &&
         read->Optional(v, where, "used_gravity", &panorama->used_gravity, &Fields::Bool) &&
         (bundle == v.end() || ReadBundle(*bundle, where + ".bundle", read, &panorama->bundle));
}

io::IoStatus ReportFromJson(const std::string& text, const std::string& source, Report* report) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::exception& e) {
    return io::IoStatus::Error(source + ": not valid JSON (" + e.what() + ")");
  }
  Fields read(source);
  Report result;
  const json* version = read.Member(root, "", "version");
  if (version == nullptr) return read.Status();
  if (!version->is_number_integer() || *version != 1) {
    return read.Error("version", "expected 1, got " + version->dump());
  }
  const json* panoramas = read.Member(root, "", "panoramas");
  if (panoramas == nullptr) return read.Status();
  if (!panoramas->is_array()) return read.Error("panoramas", "expected an array");
  for (size_t p = 0; p < panoramas->size(); ++p) {
    ReportPanorama panorama;
    if (!ReadPanorama((*panoramas)[p], source, "panoramas[" + std::to_string(p) + "]", &read,
                      &panorama)) {
      return read.Status();
    }
    result.panoramas.push_back(std::move(panorama));
  }
  const json* unregistered = read.Member(root, "", "unregistered");
  if (unregistered == nullptr) return read.Status();
  if (!unregistered->is_array()) return read.Error("unregistered", "expected an array");
  for (size_t i = 0; i < unregistered->size(); ++i) {
    ReportUnregistered image;
    if (!read.String((*unregistered)[i], "unregistered[" + std::to_string(i) + "]", &image.file)) {
      return read.Status();
    }
    result.unregistered.push_back(std::move(image));
  }
  if (const auto reasons = root.find("unregistered_reasons"); reasons != root.end()) {
    if (!reasons->is_array() || reasons->size() != result.unregistered.size()) {
      return read.Error("unregistered_reasons", "expected one entry per unregistered image");
    }
    for (size_t i = 0; i < reasons->size(); ++i) {
      const std::string where = "unregistered_reasons[" + std::to_string(i) + "]";
      std::string file;
      if (!read.Required((*reasons)[i], where, "file", &file, &Fields::String)) {
        return read.Status();
      }
      if (file != result.unregistered[i].file) {
        return read.Error(where + ".file", "is not unregistered[" + std::to_string(i) + "]");
      }
      if (!read.Required((*reasons)[i], where, "reason", &result.unregistered[i].reason,
                         &Fields::String)) {
        return read.Status();
      }
    }
  }
  const json* timings = read.Member(root, "", "timings_s");
  if (timings == nullptr) return read.Status();
  Timings& t = result.timings_s;
  for (const auto& [key, out] : {std::pair{"load", &t.load}, std::pair{"features", &t.features},
                                 std::pair{"match", &t.match}, std::pair{"pairwise", &t.pairwise},
                                 std::pair{"bundle", &t.bundle}, std::pair{"compose", &t.compose},
                                 std::pair{"total", &t.total}}) {
    if (!read.Required(*timings, "timings_s", key, out, &Fields::Number)) return read.Status();
  }
  for (const auto& [key, out] :
       {std::pair{"compose_low_resolution", &t.compose_low_resolution},
        std::pair{"compose_exposure", &t.compose_exposure},
        std::pair{"compose_seams", &t.compose_seams}, std::pair{"compose_warp", &t.compose_warp},
        std::pair{"compose_blend", &t.compose_blend},
        std::pair{"compose_output", &t.compose_output}}) {
    if (!read.Optional(*timings, "timings_s", key, out, &Fields::Number)) return read.Status();
  }
  *report = std::move(result);
  return io::IoStatus::Ok();
}

}  // namespace

io::IoStatus WriteReport(const fs::path& path, const Report& report, bool overwrite) {
  std::string error, text;
  try {
    text = ReportText(report, &error);
  } catch (const json::exception& e) {  // A string that is not UTF-8 (e.g. a file name).
    error = std::string("cannot be written as JSON (") + e.what() + ")";
  }
  if (text.empty()) return io::IoStatus::Error(path.string() + ": " + error);
  return io::WriteFileAtomically(path, text, overwrite);
}

io::IoStatus ReadReport(const fs::path& path, Report* report) {
  std::string text;
  if (io::IoStatus status = io::ReadTextFile(path, &text); !status.ok) return status;
  return ReportFromJson(text, path.string(), report);
}

}  // namespace plumb::report
