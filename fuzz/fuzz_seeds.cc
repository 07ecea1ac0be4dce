// Writes the generated seed inputs of the fuzz targets: OUT/NAME/ for each target NAME_fuzz.
// Small valid and nearly valid samples of each format, so that the fuzzers start past the syntax.
#include <OpenImageIO/imageio.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "lib/io/image.h"

namespace fs = std::filesystem;

namespace {

using Samples = std::vector<std::pair<std::string, std::string>>;  // File name, bytes.

const Samples kSidecars = {
    {"level.json", R"({"gravity": [0, 1, 0]})"},
    {"full.json", R"({"gravity": [0.1, 0.98, -0.2], "sigma_deg": 0.5, "focal_px": 3100.5,
                      "focal_35mm": 26, "note": "unknown keys are ignored"})"},
    {"angles.json", R"({"roll_deg": 12.5, "pitch_deg": -80, "sigma_deg": 1})"},
    {"both.json", R"({"gravity": [0, 1, 0], "roll_deg": 1, "pitch_deg": 2})"},
    {"zero.json", R"({"gravity": [0, 0, 0]})"},
    {"nan.json", R"({"gravity": [NaN, 1, 0]})"},
    {"nested.json", R"({"gravity": [[0], {"y": 1}, "0"], "list": [1, [2, [3]], {"a": [4]}]})"},
    {"strings.json", R"({"gravity": [1e308, -1e-308, 5], "s": "a\"b\\c\u00e9,[]{}"})"},
};

const Samples kCsvs = {
    {"gravity.csv", "file,gx,gy,gz\nIMG_1.jpg,0,1,0\nIMG_2.jpg,0.1,0.9,-0.1\n"},
    {"optional.csv",
     "# exported\nfile,gx,gy,gz,sigma_deg,focal_px,focal_35mm\r\n\"a, b.jpg\",0,1,0,0.2,,26\r\n"
     "\"q\"\"uote.jpg\",+1e-3,1,-0,1,3000,\r\n"},
    {"reordered.csv", "\xEF\xBB\xBFgz,extra,file,gy,gx\n0,x,1.jpg,1,0\n\n0,y,2.jpg,2,0.5\n"},
    {"bad.csv", "file,gx,gy,gz\nIMG_1.jpg,0,nan,0\nIMG_1.jpg,0,1\n\"open,1,2,3\n"},
};

// XMP packets in the forms the metadata reader knows: attributes, elements, self-closing.
const Samples kXmp = {
    {"dji.xmp",
     R"(<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF><rdf:Description drone-dji:GimbalRollDegree="+0.00")"
     R"( drone-dji:GimbalPitchDegree="-90.0" drone-dji:FlightRollDegree="1.5")"
     R"( drone-dji:FlightPitchDegree="-2.1"/></rdf:RDF></x:xmpmeta>)"},
    {"pix4d.xmp",
     R"(<rdf:Description><Camera:Roll>3.5</Camera:Roll><Camera:Pitch>10</Camera:Pitch>)"
     R"(</rdf:Description>)"},
    {"gpano.xmp",
     R"(<rdf:Description GPano:PoseRollDegrees='-4' GPano:PosePitchDegrees = '7.25' />)"},
};

bool WriteFile(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(out);
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// A JPEG with the packet spliced in as an APP1 segment after SOI.
std::string WithXmp(const std::string& jpeg, const std::string& packet) {
  const std::string payload = std::string("http://ns.adobe.com/xap/1.0/\0", 29) + packet;
  const size_t length = payload.size() + 2;
  std::string segment = "\xFF\xE1";
  segment += static_cast<char>(length >> 8);
  segment += static_cast<char>(length & 0xFF);
  return jpeg.substr(0, 2) + segment + payload + jpeg.substr(2);
}

// A small image with a gradient (so the codecs have something to compress) in each format.
bool WriteImages(const fs::path& dir, std::vector<fs::path>* written) {
  cv::Mat rgb(6, 8, CV_32FC3), grey(5, 3, CV_32FC1);
  cv::randu(rgb, 0.0f, 1.0f);
  cv::randu(grey, 0.0f, 1.0f);
  plumb::io::WriteOptions options;
  options.overwrite = true;
  const std::vector<std::pair<std::string, const cv::Mat*>> images = {
      {"rgb.jpg", &rgb},   {"grey.jpg", &grey}, {"rgb.png", &rgb},
      {"grey.tif", &grey}, {"rgb.tif", &rgb},   {"rgb.exr", &rgb}};
  for (const auto& [name, pixels] : images) {
    const plumb::io::IoStatus status = plumb::io::WriteImage(dir / name, *pixels, options);
    if (!status.ok) {
      std::fprintf(stderr, "%s\n", status.error.c_str());
      return false;
    }
    written->push_back(dir / name);
  }
  // EXIF orientation 6 (rotated for display), written by OIIO itself.
  const fs::path rotated = dir / "rotated.jpg";
  auto out = OIIO::ImageOutput::create(rotated.string());
  OIIO::ImageSpec spec(8, 4, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("Orientation", 6);
  spec.attribute("Exif:FocalLengthIn35mmFilm", 28);
  std::vector<unsigned char> pixels(8 * 4 * 3, 128);
  if (!out || !out->open(rotated.string(), spec) ||
      !out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) || !out->close()) {
    std::fprintf(stderr, "%s: cannot write\n", rotated.c_str());
    return false;
  }
  written->push_back(rotated);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const std::vector<std::pair<std::string, const Samples*>> text_seeds = {
      {"sidecar", &kSidecars}, {"gravity_csv", &kCsvs}, {"metadata", &kXmp}};
  for (const char* name : {"sidecar", "gravity_csv", "metadata", "image"}) {
    std::error_code ec;
    fs::create_directories(out / name, ec);
    if (ec) {
      std::fprintf(stderr, "%s: %s\n", (out / name).c_str(), ec.message().c_str());
      return 1;
    }
  }
  for (const auto& [name, samples] : text_seeds) {
    for (const auto& [file, bytes] : *samples) {
      if (!WriteFile(out / name / file, bytes)) {
        std::fprintf(stderr, "%s: cannot write\n", (out / name / file).c_str());
        return 1;
      }
    }
  }
  std::vector<fs::path> images;
  if (!WriteImages(out / "image", &images)) return 1;
  // The metadata target sees the images too, and JPEGs with each XMP packet.
  const std::string jpeg = ReadFile(out / "image" / "rgb.jpg");
  for (const auto& [file, packet] : kXmp) {
    if (!WriteFile(out / "metadata" / (file + ".jpg"), WithXmp(jpeg, packet))) return 1;
    if (!WriteFile(out / "image" / (file + ".jpg"), WithXmp(jpeg, packet))) return 1;
  }
  for (const fs::path& image : images) {
    if (!WriteFile(out / "metadata" / image.filename(), ReadFile(image))) return 1;
  }
  return 0;
}
