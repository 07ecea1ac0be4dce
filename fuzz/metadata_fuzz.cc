// libFuzzer target: gravity and focal from an image's metadata bytes (ParseImageMetadata): the
// input as a whole JPEG and as a whole HEIF file, then as the XMP packet and as the EXIF block of a
// minimal JPEG, so that the packet and TIFF parsers see the bytes whatever their container.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz/fuzz_check.h"
#include "lib/io/metadata.h"

namespace {

// A JPEG holding only SOI, one APP1 segment (signature + payload, cut to fit) and EOI.
std::string JpegWithApp1(std::string_view signature, std::string_view payload) {
  const size_t kMaxSegmentPayload = 65533;  // The 16-bit length counts itself.
  payload = payload.substr(0, kMaxSegmentPayload - signature.size());
  const size_t length = 2 + signature.size() + payload.size();
  std::string jpeg = "\xFF\xD8\xFF\xE1";
  jpeg += static_cast<char>(length >> 8);
  jpeg += static_cast<char>(length & 0xFF);
  jpeg.append(signature);
  jpeg.append(payload);
  jpeg += "\xFF\xD9";
  return jpeg;
}

void Check(std::string_view bytes, const std::string& format) {
  using plumb::fuzz::Require;
  // A 12 MP header without attributes: the focal and gravity come from the bytes alone.
  const OIIO::ImageSpec spec(4000, 3000, 3, OIIO::TypeDesc::UINT8);
  plumb::io::ImageMetadata metadata;
  const plumb::io::IoStatus status =
      plumb::io::ParseImageMetadata(bytes, format, spec, plumb::io::MetadataOptions(), &metadata);
  Require(status.ok, "malformed metadata never fails the read");
  Require(metadata.sensor_orientation >= 1 && metadata.sensor_orientation <= 8, "orientation");
  if (metadata.gravity_in_stored_camera) {
    const double norm = metadata.gravity_in_stored_camera->norm();
    Require(std::isfinite(norm) && std::abs(norm - 1.0) < 1e-9, "gravity of unit length");
    Require(!metadata.gravity_source.empty(), "gravity names its source");
  }
  if (metadata.focal_px) {
    Require(std::isfinite(*metadata.focal_px) && *metadata.focal_px > 0, "focal_px positive");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  Check(bytes, "jpeg");
  Check(bytes, "heif");
  Check(JpegWithApp1(std::string_view("http://ns.adobe.com/xap/1.0/\0", 29), bytes), "jpeg");
  Check(JpegWithApp1(std::string_view("Exif\0\0", 6), bytes), "jpeg");
  return 0;
}
