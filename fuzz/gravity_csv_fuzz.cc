// libFuzzer target: the text of a folder's gravity.csv (ParseGravityCsv).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/fuzz_check.h"
#include "lib/io/sidecar.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using plumb::fuzz::Require;
  const std::string text(reinterpret_cast<const char*>(data), size);
  plumb::io::GravityTable table;
  const plumb::io::IoStatus status = plumb::io::ParseGravityCsv(text, "gravity.csv", &table);
  if (!status.ok) {
    Require(status.error.rfind("gravity.csv", 0) == 0, "the error names the file");
    return 0;
  }
  for (const auto& [file, reading] : table.by_file) {
    Require(!file.empty(), "a file name");
    Require(std::abs(reading.gravity_in_camera.norm() - 1.0) < 1e-9, "gravity of unit length");
    Require(std::isfinite(reading.sigma_deg) && reading.sigma_deg > 0, "sigma_deg positive");
    Require(reading.source.rfind("gravity.csv:", 0) == 0, "the source names the line");
  }
  return 0;
}
