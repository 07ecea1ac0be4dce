#include "lib/io/sidecar.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "lib/io/atomic_file.h"
#include "lib/io/json_text.h"
#include "solvers/gravity.h"

namespace plumb::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Reads an optional positive finite number; *error set when present but invalid.
bool OptionalPositive(const json& object, const char* key, const std::string& source,
                      std::optional<double>* value, std::string* error) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return true;
  if (!it->is_number() || !std::isfinite(it->get<double>()) || it->get<double>() <= 0.0) {
    *error = source + ": \"" + key + "\" must be a positive number, got " + it->dump();
    return false;
  }
  *value = it->get<double>();
  return true;
}

bool RequiredFinite(const json& object, const char* key, const std::string& source, double* value,
                    std::string* error) {
  const auto it = object.find(key);
  if (it == object.end()) {
    *error = source + ": missing \"" + key + "\" (a number in degrees)";
    return false;
  }
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    *error = source + ": \"" + key + "\" must be a finite number, got " + it->dump();
    return false;
  }
  *value = it->get<double>();
  return true;
}

// Normalises a gravity vector, rejecting zero length and non-finite entries.
bool NormaliseGravity(const Vec3& g, const std::string& where, Vec3* unit, std::string* error) {
  const double norm = g.norm();
  if (!g.allFinite() || !std::isfinite(norm)) {
    *error = where + ": gravity must be three finite numbers";
    return false;
  }
  if (norm < 1e-12) {
    *error = where + ": gravity has zero length (expected the non-zero direction things fall)";
    return false;
  }
  *unit = g / norm;
  return true;
}

std::string Trim(const std::string& s) {
  const size_t begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  const size_t end = s.find_last_not_of(" \t");
  return s.substr(begin, end - begin + 1);
}

// "FILE:LINE:COLUMN: not valid JSON: what the parser expected", without the library's prefix; a
// hint for NaN and infinities, which JSON does not have.
std::string JsonSyntaxError(const std::string& text, const std::string& source_name,
                            const json::parse_error& e) {
  const size_t at = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
  const size_t line = 1 + std::count(text.begin(), text.begin() + at, '\n');
  const size_t line_start = text.rfind('\n', at == 0 ? 0 : at - 1);
  const size_t column = line_start == std::string::npos || at == 0 ? at + 1 : at - line_start;
  std::string what = e.what();
  // nlohmann: "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ...".
  if (const size_t c = what.find("column "); c != std::string::npos) {
    if (const size_t colon = what.find(": ", c); colon != std::string::npos) {
      what = what.substr(colon + 2);
    }
  }
  std::string message = source_name + ":" + std::to_string(line) + ":" + std::to_string(column) +
                        ": not valid JSON: " + what;
  for (const char* word : {"NaN", "Infinity"}) {
    if (text.find(word) != std::string::npos) {
      message += " (JSON has no NaN or Infinity: the gravity must be finite numbers)";
      break;
    }
  }
  return message;
}

// Splits one CSV line on commas; a field may be double-quoted ("" is a quote inside one).
bool SplitCsvLine(const std::string& line, std::vector<std::string>* fields) {
  fields->clear();
  std::string field;
  bool quoted = false, was_quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"' && Trim(field).empty()) {
      quoted = was_quoted = true;
      field.clear();
    } else if (c == ',') {
      fields->push_back(was_quoted ? field : Trim(field));
      field.clear();
      was_quoted = false;
    } else {
      field += c;
    }
  }
  if (quoted) return false;  // Unterminated quote.
  fields->push_back(was_quoted ? field : Trim(field));
  return true;
}

bool ParseDouble(const std::string& text, double* value) {
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  if (begin != end && *begin == '+') ++begin;
  if (begin == end) return false;
  const auto [ptr, ec] = std::from_chars(begin, end, *value);
  return ec == std::errc() && ptr == end;
}

}  // namespace

fs::path SidecarPathFor(const fs::path& image_path) {
  fs::path sidecar = image_path;
  sidecar.replace_extension(".json");
  return sidecar;
}

IoStatus ParseGravitySidecar(const std::string& json_text, const std::string& source_name,
                             GravityReading* reading) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::parse_error& e) {
    return IoStatus::Error(JsonSyntaxError(json_text, source_name, e));
  } catch (const json::exception& e) {
    return IoStatus::Error(source_name + ": not valid JSON (" + e.what() + ")");
  }
  if (!root.is_object()) {
    return IoStatus::Error(source_name +
                           ": expected a JSON object such as {\"gravity\": [0, 1, 0]}, got " +
                           std::string(root.type_name()));
  }
  GravityReading result;
  result.source = source_name;
  std::string error;
  const bool has_gravity = root.contains("gravity");
  const bool has_angles = root.contains("roll_deg") || root.contains("pitch_deg");
  if (has_gravity && has_angles) {
    return IoStatus::Error(
        source_name + ": holds both \"gravity\" and \"roll_deg\"/\"pitch_deg\"; give one form");
  }
  if (has_gravity) {
    const json& g = root["gravity"];
    if (!g.is_array() || g.size() != 3 ||
        !std::all_of(g.begin(), g.end(), [](const json& v) { return v.is_number(); })) {
      return IoStatus::Error(source_name + ": \"gravity\" must be an array of 3 numbers, got " +
                             g.dump());
    }
    const Vec3 raw(g[0].get<double>(), g[1].get<double>(), g[2].get<double>());
    if (!NormaliseGravity(raw, source_name, &result.gravity_in_camera, &error)) {
      return IoStatus::Error(error);
    }
  } else if (has_angles) {
    double roll_deg = 0.0, pitch_deg = 0.0;
    if (!RequiredFinite(root, "roll_deg", source_name, &roll_deg, &error) ||
        !RequiredFinite(root, "pitch_deg", source_name, &pitch_deg, &error)) {
      return IoStatus::Error(error);
    }
    result.gravity_in_camera =
        GravityFromAlignment(AlignmentFromRollPitch(roll_deg * kDegToRad, pitch_deg * kDegToRad));
  } else {
    return IoStatus::Error(source_name +
                           ": missing \"gravity\": [gx, gy, gz] (or \"roll_deg\" and "
                           "\"pitch_deg\")");
  }
  std::optional<double> sigma;
  if (!OptionalPositive(root, "sigma_deg", source_name, &sigma, &error) ||
      !OptionalPositive(root, "focal_px", source_name, &result.focal_px, &error) ||
      !OptionalPositive(root, "focal_35mm", source_name, &result.focal_35mm, &error)) {
    return IoStatus::Error(error);
  }
  if (sigma) result.sigma_deg = *sigma;
  *reading = std::move(result);
  return IoStatus::Ok();
}

IoStatus ReadGravitySidecar(const fs::path& image_path, std::optional<GravityReading>* reading) {
  reading->reset();
  const fs::path sidecar = SidecarPathFor(image_path);
  std::error_code ec;
  if (!fs::exists(sidecar, ec)) return IoStatus::Ok();
  std::string text;
  if (IoStatus status = ReadTextFile(sidecar, &text); !status.ok) return status;
  GravityReading parsed;
  if (IoStatus status = ParseGravitySidecar(text, sidecar.string(), &parsed); !status.ok) {
    return status;
  }
  *reading = std::move(parsed);
  return IoStatus::Ok();
}

IoStatus ParseGravityCsv(const std::string& csv_text, const std::string& source_name,
                         GravityTable* table) {
  GravityTable result;
  std::istringstream lines(csv_text);
  std::string line;
  std::vector<std::string> fields;
  int line_number = 0;
  int col_file = -1, col_gx = -1, col_gy = -1, col_gz = -1, col_sigma = -1, col_focal = -1,
      col_focal35 = -1;
  size_t num_columns = 0;
  bool have_header = false;
  while (std::getline(lines, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line_number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // UTF-8 BOM.
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const std::string where = source_name + ":" + std::to_string(line_number);
    if (!SplitCsvLine(line, &fields)) {
      return IoStatus::Error(where + ": unterminated double quote");
    }
    if (!have_header) {
      for (size_t i = 0; i < fields.size(); ++i) {
        const std::string& name = fields[i];
        int* column = name == "file"         ? &col_file
                      : name == "gx"         ? &col_gx
                      : name == "gy"         ? &col_gy
                      : name == "gz"         ? &col_gz
                      : name == "sigma_deg"  ? &col_sigma
                      : name == "focal_px"   ? &col_focal
                      : name == "focal_35mm" ? &col_focal35
                                             : nullptr;
        if (column == nullptr) continue;  // Extra columns are allowed and ignored.
        if (*column >= 0) return IoStatus::Error(where + ": column \"" + name + "\" appears twice");
        *column = static_cast<int>(i);
      }
      if (col_file < 0 || col_gx < 0 || col_gy < 0 || col_gz < 0) {
        return IoStatus::Error(where +
                               ": expected the header file,gx,gy,gz (optional sigma_deg), "
                               "got \"" +
                               trimmed + "\"");
      }
      num_columns = fields.size();
      have_header = true;
      continue;
    }
    if (fields.size() != num_columns) {
      return IoStatus::Error(where + ": expected " + std::to_string(num_columns) +
                             " comma-separated fields as in the header, got " +
                             std::to_string(fields.size()));
    }
    const std::string& file = fields[col_file];
    if (file.empty()) return IoStatus::Error(where + ": empty file name");
    if (result.by_file.count(file)) {
      return IoStatus::Error(where + ": \"" + file + "\" is listed twice");
    }
    Vec3 raw;
    const int gravity_columns[3] = {col_gx, col_gy, col_gz};
    const char* gravity_names[3] = {"gx", "gy", "gz"};
    for (int k = 0; k < 3; ++k) {
      if (!ParseDouble(fields[gravity_columns[k]], &raw[k])) {
        return IoStatus::Error(where + ": " + gravity_names[k] + " must be a number, got \"" +
                               fields[gravity_columns[k]] + "\"");
      }
    }
    GravityReading reading;
    reading.source = where;
    std::string error;
    if (!NormaliseGravity(raw, where, &reading.gravity_in_camera, &error)) {
      return IoStatus::Error(error);
    }
    const std::pair<int, const char*> optional_columns[3] = {
        {col_sigma, "sigma_deg"}, {col_focal, "focal_px"}, {col_focal35, "focal_35mm"}};
    for (const auto& [column, name] : optional_columns) {
      if (column < 0 || fields[column].empty()) continue;
      double value = 0.0;
      if (!ParseDouble(fields[column], &value) || !std::isfinite(value) || value <= 0.0) {
        return IoStatus::Error(where + ": " + name + " must be a positive number, got \"" +
                               fields[column] + "\"");
      }
      if (column == col_sigma) reading.sigma_deg = value;
      if (column == col_focal) reading.focal_px = value;
      if (column == col_focal35) reading.focal_35mm = value;
    }
    result.by_file.emplace(file, std::move(reading));
  }
  if (!have_header) {
    return IoStatus::Error(source_name + ": empty; expected the header file,gx,gy,gz");
  }
  *table = std::move(result);
  return IoStatus::Ok();
}

IoStatus ReadGravityCsv(const fs::path& csv_path, GravityTable* table) {
  *table = GravityTable();
  std::error_code ec;
  if (!fs::exists(csv_path, ec)) return IoStatus::Ok();
  std::string text;
  if (IoStatus status = ReadTextFile(csv_path, &text); !status.ok) return status;
  return ParseGravityCsv(text, csv_path.string(), table);
}

IoStatus FindGravity(const fs::path& image_path, std::optional<GravityReading>* reading) {
  if (IoStatus status = ReadGravitySidecar(image_path, reading); !status.ok || *reading) {
    return status;
  }
  GravityTable table;
  if (IoStatus status = ReadGravityCsv(image_path.parent_path() / "gravity.csv", &table);
      !status.ok) {
    return status;
  }
  const auto it = table.by_file.find(image_path.filename().string());
  if (it != table.by_file.end()) *reading = it->second;
  return IoStatus::Ok();
}

IoStatus WriteGravitySidecar(const fs::path& json_path, const GravityReading& reading,
                             bool overwrite) {
  nlohmann::ordered_json root;
  const Vec3& g = reading.gravity_in_camera;
  root["gravity"] = {g.x(), g.y(), g.z()};
  root["sigma_deg"] = reading.sigma_deg;
  if (reading.focal_px) root["focal_px"] = *reading.focal_px;
  if (reading.focal_35mm) root["focal_35mm"] = *reading.focal_35mm;
  return WriteFileAtomically(json_path, PrettyJson(root) + "\n", overwrite);
}

}  // namespace plumb::io
