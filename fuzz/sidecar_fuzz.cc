// libFuzzer target: the JSON text of a gravity sidecar (ParseGravitySidecar), and PrettyJson on
// any text that parses as JSON (it must keep the value).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "fuzz/fuzz_check.h"
#include "lib/io/json_text.h"
#include "lib/io/sidecar.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using plumb::fuzz::Require;
  const std::string text(reinterpret_cast<const char*>(data), size);
  plumb::io::GravityReading reading;
  const plumb::io::IoStatus status = plumb::io::ParseGravitySidecar(text, "fuzz.json", &reading);
  if (status.ok) {
    Require(std::abs(reading.gravity_in_camera.norm() - 1.0) < 1e-9, "gravity of unit length");
    Require(std::isfinite(reading.sigma_deg) && reading.sigma_deg > 0, "sigma_deg positive");
    Require(!reading.focal_px || *reading.focal_px > 0, "focal_px positive");
    Require(!reading.focal_35mm || *reading.focal_35mm > 0, "focal_35mm positive");
  } else {
    Require(status.error.rfind("fuzz.json", 0) == 0, "the error names the file");
  }

  const auto value = nlohmann::ordered_json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!value.is_discarded()) {
    const auto again = nlohmann::ordered_json::parse(plumb::io::PrettyJson(value), nullptr, false);
    Require(again == value, "PrettyJson keeps the value");
  }
  return 0;
}
