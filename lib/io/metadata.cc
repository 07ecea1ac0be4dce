#include "lib/io/metadata.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <string_view>

#include "lib/io/jpeg_segments.h"
#include "solvers/gravity.h"

namespace plumb::io {

namespace fs = std::filesystem;

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// Metadata blocks are small; anything larger is corrupt and skipped rather than read.
constexpr uint64_t kMaxBlockBytes = 4 << 20;

// Random access to a file's bytes: the open file (only the metadata blocks are read, not the
// pixels), or the same bytes in memory.
class ByteSource {
 public:
  ByteSource(std::ifstream* file, uint64_t size) : file_(file), size_(size) {}
  explicit ByteSource(std::string_view bytes) : bytes_(bytes), size_(bytes.size()) {}

  uint64_t size() const { return size_; }

  // Bytes [offset, offset + size) into *out; false when they are not all there or too many.
  bool Read(uint64_t offset, uint64_t size, std::string* out) const {
    if (size > kMaxBlockBytes || offset > size_ || size > size_ - offset) return false;
    if (file_ == nullptr) {
      out->assign(bytes_.substr(offset, size));
      return true;
    }
    out->assign(size, '\0');
    file_->clear();
    file_->seekg(static_cast<std::streamoff>(offset));
    file_->read(out->data(), static_cast<std::streamsize>(size));
    return file_->gcount() == static_cast<std::streamsize>(size);
  }

 private:
  std::ifstream* file_ = nullptr;
  std::string_view bytes_;
  uint64_t size_ = 0;
};

uint64_t BigEndian(std::string_view bytes, size_t offset, int size) {
  uint64_t value = 0;
  for (int k = 0; k < size; ++k) value = value << 8 | static_cast<uint8_t>(bytes[offset + k]);
  return value;
}

// ---- TIFF structures: the EXIF block and the maker notes inside it.

struct IfdEntry {
  uint16_t type = 0;
  uint32_t count = 0;
  size_t value_offset = 0;  // Of the value's bytes in the block (inline or pointed to).
};
using Ifd = std::map<uint16_t, IfdEntry>;

class TiffBlock {
 public:
  TiffBlock(std::string_view bytes, bool big_endian) : bytes_(bytes), big_endian_(big_endian) {}

  // A block starting with a TIFF header ("II*\0" or "MM\0*"); std::nullopt otherwise.
  static std::optional<TiffBlock> FromHeader(std::string_view bytes) {
    if (bytes.size() < 8) return std::nullopt;
    if (bytes.substr(0, 4) == std::string_view("II*\0", 4)) return TiffBlock(bytes, false);
    if (bytes.substr(0, 4) == std::string_view("MM\0*", 4)) return TiffBlock(bytes, true);
    return std::nullopt;
  }

  std::string_view bytes() const { return bytes_; }

  std::optional<uint32_t> Unsigned(size_t offset, int size) const {
    if (offset > bytes_.size() || bytes_.size() - offset < static_cast<size_t>(size))
      return std::nullopt;
    uint32_t value = 0;
    for (int k = 0; k < size; ++k) {
      const uint32_t byte = static_cast<uint8_t>(bytes_[offset + k]);
      value |= big_endian_ ? byte << (8 * (size - 1 - k)) : byte << (8 * k);
    }
    return value;
  }

  // The IFD at ifd_offset; value offsets in it count from `base` (the TIFF header for EXIF and
  // Ricoh, the maker note's start for Apple). False when it does not fit in the block.
  bool ReadIfd(size_t ifd_offset, size_t base, Ifd* ifd) const {
    const std::optional<uint32_t> count = Unsigned(ifd_offset, 2);
    if (!count || *count > 1000) return false;
    for (uint32_t k = 0; k < *count; ++k) {
      const size_t at = ifd_offset + 2 + 12 * k;
      const auto tag = Unsigned(at, 2), type = Unsigned(at + 2, 2), n = Unsigned(at + 4, 4);
      const auto pointer = Unsigned(at + 8, 4);
      if (!tag || !type || !n || !pointer) return false;
      static constexpr int kTypeBytes[] = {0, 1, 1, 2, 4, 8, 1, 1, 2, 4, 8, 4, 8, 4};
      if (*type >= std::size(kTypeBytes) || kTypeBytes[*type] == 0) continue;
      const uint64_t size = static_cast<uint64_t>(kTypeBytes[*type]) * *n;
      const uint64_t value_offset = size <= 4 ? at + 8 : static_cast<uint64_t>(base) + *pointer;
      if (value_offset + size > bytes_.size()) continue;  // A broken entry; the others may do.
      (*ifd)[static_cast<uint16_t>(*tag)] = {static_cast<uint16_t>(*type), *n,
                                             static_cast<size_t>(value_offset)};
    }
    return true;
  }

  // Element i of a SHORT/LONG/SRATIONAL entry.
  std::optional<uint32_t> Integer(const IfdEntry& e, uint32_t i = 0) const {
    if (i >= e.count) return std::nullopt;
    if (e.type == 3) return Unsigned(e.value_offset + 2 * i, 2);
    if (e.type == 4 || e.type == 13) return Unsigned(e.value_offset + 4 * i, 4);
    return std::nullopt;
  }
  std::optional<double> SignedRational(const IfdEntry& e, uint32_t i) const {
    if (e.type != 10 || i >= e.count) return std::nullopt;
    const auto num = Unsigned(e.value_offset + 8 * i, 4),
               den = Unsigned(e.value_offset + 8 * i + 4, 4);
    if (!num || !den || *den == 0) return std::nullopt;
    return static_cast<double>(static_cast<int32_t>(*num)) / static_cast<int32_t>(*den);
  }

 private:
  std::string_view bytes_;
  bool big_endian_;
};

// What the EXIF block gives beyond OIIO's attributes.
struct ExifExtras {
  std::optional<int> orientation;
  std::optional<Vec3> apple_acceleration_g;
  std::optional<Vec2> ricoh_roll_pitch_deg;
};

void ReadAppleMakerNote(std::string_view note, ExifExtras* extras) {
  // "Apple iOS\0", a version, then "MM"/"II" and the IFD; offsets count from the note's start.
  if (note.size() < 16 || note.substr(0, 10) != std::string_view("Apple iOS\0", 10)) return;
  const TiffBlock block(note, note.substr(12, 2) != "II");
  Ifd ifd;
  if (!block.ReadIfd(14, 0, &ifd)) return;
  const auto it = ifd.find(0x0008);  // AccelerationVector, SRATIONAL[3] in g.
  if (it == ifd.end()) return;
  const auto x = block.SignedRational(it->second, 0), y = block.SignedRational(it->second, 1),
             z = block.SignedRational(it->second, 2);
  if (x && y && z) extras->apple_acceleration_g = Vec3(*x, *y, *z);
}

void ReadRicohMakerNote(const TiffBlock& exif, size_t note_offset, ExifExtras* extras) {
  // "Ricoh\0\0\0" then an IFD with offsets from the TIFF header; tag 0x4001 points to the THETA
  // subdirectory whose tag 3 holds roll and pitch as SRATIONAL[2] (degrees).
  const std::string_view header = exif.bytes().substr(note_offset, 8);
  if (header != std::string_view("Ricoh\0\0\0", 8)) return;
  Ifd note, theta;
  if (!exif.ReadIfd(note_offset + 8, 0, &note)) return;
  const auto sub = note.find(0x4001);
  if (sub == note.end()) return;
  const std::optional<uint32_t> theta_offset = exif.Integer(sub->second);
  if (!theta_offset || !exif.ReadIfd(*theta_offset, 0, &theta)) return;
  const auto it = theta.find(0x0003);
  if (it == theta.end()) return;
  const auto roll = exif.SignedRational(it->second, 0), pitch = exif.SignedRational(it->second, 1);
  if (roll && pitch) extras->ricoh_roll_pitch_deg = Vec2(*roll, *pitch);
}

ExifExtras ReadExifBlock(std::string_view bytes) {
  ExifExtras extras;
  const std::optional<TiffBlock> exif = TiffBlock::FromHeader(bytes);
  if (!exif) return extras;
  Ifd ifd0, exif_ifd;
  const std::optional<uint32_t> ifd0_offset = exif->Unsigned(4, 4);
  if (!ifd0_offset || !exif->ReadIfd(*ifd0_offset, 0, &ifd0)) return extras;
  if (const auto it = ifd0.find(0x0112); it != ifd0.end()) {
    if (const auto v = exif->Integer(it->second); v && *v >= 1 && *v <= 8) {
      extras.orientation = static_cast<int>(*v);
    }
  }
  const auto pointer = ifd0.find(0x8769);
  if (pointer == ifd0.end()) return extras;
  const std::optional<uint32_t> exif_offset = exif->Integer(pointer->second);
  if (!exif_offset || !exif->ReadIfd(*exif_offset, 0, &exif_ifd)) return extras;
  const auto note = exif_ifd.find(0x927C);  // MakerNote.
  if (note == exif_ifd.end() || note->second.type != 7) return extras;
  ReadAppleMakerNote(bytes.substr(note->second.value_offset, note->second.count), &extras);
  ReadRicohMakerNote(*exif, note->second.value_offset, &extras);
  return extras;
}

// ---- Containers: where the EXIF block and the XMP packet sit in the file.

struct RawBlocks {
  std::string exif;  // From its TIFF header on.
  std::string xmp;   // The packet text.
};

// JPEG: APP1 segments before the scan ("Exif\0\0" + TIFF; the XMP namespace URI + packet).
void ReadJpegBlocks(const ByteSource& file, RawBlocks* blocks) {
  static constexpr std::string_view kExif("Exif\0\0", 6);
  static constexpr std::string_view kXmp("http://ns.adobe.com/xap/1.0/\0", 29);
  const ReadBytes read = [&file](uint64_t offset, uint64_t size, std::string* out) {
    out->clear();
    if (offset < file.size()) file.Read(offset, std::min(size, file.size() - offset), out);
  };
  ForEachJpegHeaderSegment(read, [blocks](const JpegSegment& segment) {
    if (segment.marker != 0xE1 || segment.truncated) return true;
    const std::string& payload = segment.payload;
    if (blocks->exif.empty() && payload.compare(0, kExif.size(), kExif) == 0) {
      blocks->exif = payload.substr(kExif.size());
    } else if (blocks->xmp.empty() && payload.compare(0, kXmp.size(), kXmp) == 0) {
      blocks->xmp = payload.substr(kXmp.size());
    }
    return true;
  });
}

// One ISO-BMFF box: its type and the range of its content.
struct Box {
  std::string type;
  uint64_t begin = 0, end = 0;
};

// The boxes in bytes[begin, end).
std::vector<Box> ChildBoxes(std::string_view bytes, uint64_t begin, uint64_t end) {
  std::vector<Box> boxes;
  while (begin + 8 <= end && boxes.size() < 10000) {
    uint64_t size = BigEndian(bytes, begin, 4), header = 8;
    if (size == 1) {
      if (begin + 16 > end) break;
      size = BigEndian(bytes, begin + 8, 8), header = 16;
    } else if (size == 0) {
      size = end - begin;
    }
    if (size < header || size > end - begin) break;
    boxes.push_back({std::string(bytes.substr(begin + 4, 4)), begin + header, begin + size});
    begin += size;
  }
  return boxes;
}

// HEIF: the 'Exif' item of the meta box (found through iinf, located through iloc). Its payload
// starts with a 4-byte offset to the TIFF header.
void ReadHeifExif(const ByteSource& file, RawBlocks* blocks) {
  const uint64_t file_size = file.size();
  std::string meta;
  uint64_t pos = 0;
  for (int box = 0; box < 100 && pos + 16 <= file_size; ++box) {
    std::string head;
    if (!file.Read(pos, 16, &head)) return;
    uint64_t size = BigEndian(head, 0, 4), header = 8;
    if (size == 1) size = BigEndian(head, 8, 8), header = 16;
    if (size == 0) size = file_size - pos;
    if (size < header || size > file_size - pos) return;
    if (head.compare(4, 4, "meta") == 0) {
      if (!file.Read(pos + header, size - header, &meta)) return;
      break;
    }
    pos += size;
  }
  if (meta.size() < 4) return;
  const std::string_view m(meta);
  uint64_t exif_id = 0, idat_begin = 0, idat_end = 0;
  bool have_id = false;
  Box iloc;
  for (const Box& box : ChildBoxes(m, 4, m.size())) {  // meta is a full box: skip version+flags.
    if (box.type == "iinf" && box.end - box.begin >= 6) {
      const bool wide = m[box.begin] != 0;
      for (const Box& infe : ChildBoxes(m, box.begin + (wide ? 8 : 6), box.end)) {
        const int version = static_cast<uint8_t>(m[infe.begin]);
        const int id_bytes = version == 2 ? 2 : 4;
        if (infe.type != "infe" || version < 2 || infe.end - infe.begin < 10u + id_bytes) continue;
        if (m.substr(infe.begin + 4 + id_bytes + 2, 4) == "Exif") {
          exif_id = BigEndian(m, infe.begin + 4, id_bytes), have_id = true;
        }
      }
    } else if (box.type == "iloc") {
      iloc = box;
    } else if (box.type == "idat") {
      idat_begin = box.begin, idat_end = box.end;
    }
  }
  if (!have_id || iloc.end - iloc.begin < 8) return;
  // iloc: version, flags, field sizes, then per item its extents.
  const int version = static_cast<uint8_t>(m[iloc.begin]);
  const int offset_size = static_cast<uint8_t>(m[iloc.begin + 4]) >> 4;
  const int length_size = static_cast<uint8_t>(m[iloc.begin + 4]) & 15;
  const int base_size = static_cast<uint8_t>(m[iloc.begin + 5]) >> 4;
  const int index_size = version >= 1 ? static_cast<uint8_t>(m[iloc.begin + 5]) & 15 : 0;
  uint64_t at = iloc.begin + 6;
  auto field = [&](int size, uint64_t* value) {
    if (size != 0 && size != 2 && size != 4 && size != 8) return false;
    if (at + size > iloc.end) return false;
    *value = size == 0 ? 0 : BigEndian(m, at, size);
    at += size;
    return true;
  };
  uint64_t items = 0;
  if (!field(version < 2 ? 2 : 4, &items)) return;
  for (uint64_t i = 0; i < items; ++i) {
    uint64_t id = 0, method = 0, unused = 0, base = 0, extents = 0;
    if (!field(version < 2 ? 2 : 4, &id)) return;
    if (version >= 1 && !field(2, &method)) return;
    if (!field(2, &unused) || !field(base_size, &base) || !field(2, &extents)) return;
    std::string payload;
    for (uint64_t e = 0; e < extents; ++e) {
      uint64_t offset = 0, length = 0;
      if (!field(index_size, &unused) || !field(offset_size, &offset) ||
          !field(length_size, &length)) {
        return;
      }
      if (id != exif_id) continue;
      // The fields are 64-bit: bound each term, as their sum can wrap around.
      if (offset > std::numeric_limits<uint64_t>::max() - base) return;
      std::string part;
      const uint64_t idat_size = idat_end - idat_begin;
      if ((method & 15) == 0) {
        if (!file.Read(base + offset, length, &part)) return;
      } else if ((method & 15) == 1 && base + offset <= idat_size &&
                 length <= idat_size - (base + offset)) {
        part = meta.substr(idat_begin + base + offset, length);
      } else {
        return;
      }
      payload += part;
      if (payload.size() > kMaxBlockBytes) return;
    }
    if (id != exif_id) continue;
    if (payload.size() < 4) return;
    const uint64_t skip = BigEndian(payload, 0, 4);
    if (skip <= payload.size() - 4) blocks->exif = payload.substr(4 + skip);
    return;
  }
}

// ---- XMP values: OIIO's attribute, else the packet's own text.

std::optional<double> ParseNumber(const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (end == begin || !std::isfinite(value)) return std::nullopt;
  return value;
}

// `name="value"` (attribute form) or `<name>value</name>` (element form) in the packet.
std::optional<double> PacketNumber(std::string_view packet, std::string_view name) {
  auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
  for (size_t at = packet.find(name); at != std::string_view::npos;
       at = packet.find(name, at + 1)) {
    if (at == 0 || !(is_space(packet[at - 1]) || packet[at - 1] == '<')) continue;
    size_t k = at + name.size();
    while (k < packet.size() && is_space(packet[k])) ++k;
    if (k >= packet.size()) break;
    size_t begin = 0, end = 0;
    if (packet[k] == '=' && packet[at - 1] != '<') {
      ++k;
      while (k < packet.size() && is_space(packet[k])) ++k;
      if (k >= packet.size() || (packet[k] != '"' && packet[k] != '\'')) continue;
      begin = k + 1;
      end = packet.find(packet[k], begin);
    } else if (packet[k] == '>' && packet[at - 1] == '<') {
      begin = k + 1;
      end = packet.find('<', begin);
    } else {
      continue;
    }
    if (end == std::string_view::npos) break;
    if (const auto value = ParseNumber(std::string(packet.substr(begin, end - begin))))
      return value;
  }
  return std::nullopt;
}

std::optional<double> AttributeNumber(const OIIO::ImageSpec& spec, const std::string& name) {
  const OIIO::ParamValue* p = spec.find_attribute(name);
  if (p == nullptr) return std::nullopt;
  if (p->type().basetype == OIIO::TypeDesc::STRING) return ParseNumber(p->get_string());
  const double value = p->get_float_indexed(0, NAN);  // Camera:* come as repeated arrays.
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<double> XmpNumber(const OIIO::ImageSpec& spec, const RawBlocks& raw,
                                const std::string& name) {
  if (auto value = AttributeNumber(spec, name)) return value;
  return PacketNumber(raw.xmp, name);
}

std::optional<Vec2> XmpRollPitch(const OIIO::ImageSpec& spec, const RawBlocks& raw,
                                 const std::string& roll, const std::string& pitch) {
  const auto r = XmpNumber(spec, raw, roll), p = XmpNumber(spec, raw, pitch);
  if (!r || !p) return std::nullopt;
  return Vec2(*r, *p);
}

void FindGravity(const OIIO::ImageSpec& spec, const RawBlocks& raw, const ExifExtras& extras,
                 ImageMetadata* out) {
  auto set = [&](std::optional<Vec3> g, const char* source) {
    if (!g || !(g->norm() > 0) || !g->allFinite()) {
      out->notes.push_back(std::string(source) + ": unusable values");
      return false;
    }
    out->gravity_in_stored_camera = g->normalized();
    out->gravity_source = source;
    return true;
  };
  if (const auto a =
          XmpRollPitch(spec, raw, "drone-dji:GimbalRollDegree", "drone-dji:GimbalPitchDegree")) {
    if (set(GravityFromRollPitchDeg((*a)[0], (*a)[1]), "xmp:drone-dji")) return;
  }
  if (const auto a =
          XmpRollPitch(spec, raw, "drone-dji:FlightRollDegree", "drone-dji:FlightPitchDegree")) {
    if (set(GravityFromRollPitchDeg((*a)[0], (*a)[1]), "xmp:drone-dji-flight")) return;
  }
  if (const auto a = XmpRollPitch(spec, raw, "Camera:Roll", "Camera:Pitch")) {
    if (set(GravityFromPix4dDeg((*a)[0], (*a)[1]), "xmp:pix4d")) return;
  }
  if (const auto a = XmpRollPitch(spec, raw, "GPano:PoseRollDegrees", "GPano:PosePitchDegrees")) {
    if (set(GravityFromRollPitchDeg((*a)[0], (*a)[1]), "xmp:gpano")) return;
  }
  if (extras.apple_acceleration_g) {
    const std::string lens = spec.get_string_attribute("Exif:LensModel");
    if (lens.find("front") != std::string::npos) {
      out->notes.push_back("makernote:apple: front camera (lens \"" + lens +
                           "\"), its axes are not the rear camera's: not used");
    } else if (set(GravityFromAppleAcceleration(*extras.apple_acceleration_g), "makernote:apple")) {
      return;
    }
  }
  if (extras.ricoh_roll_pitch_deg) {
    const Vec2& a = *extras.ricoh_roll_pitch_deg;
    if (set(GravityFromRollPitchDeg(a[0], a[1]), "makernote:ricoh-theta")) return;
  }
}

double FieldOfViewDeg(double focal_px, int width, int height) {
  return 2.0 * std::atan(0.5 * std::max(width, height) / focal_px) / kDegToRad;
}

void FindFocal(const OIIO::ImageSpec& spec, const MetadataOptions& options, ImageMetadata* out) {
  auto positive = [&](const char* name) -> std::optional<double> {
    const auto v = AttributeNumber(spec, name);
    return v && *v > 0 ? v : std::nullopt;
  };
  out->focal_mm = positive("Exif:FocalLength");
  out->focal_35mm = positive("Exif:FocalLengthIn35mmFilm");
  const auto resolution = positive("Exif:FocalPlaneXResolution");
  const int unit = spec.get_int_attribute("Exif:FocalPlaneResolutionUnit", 2);  // EXIF: inches.
  const double mm_per_unit = unit == 2 ? 25.4 : unit == 3 ? 10.0 : unit == 4 ? 1.0 : 0.0;
  if (resolution && mm_per_unit > 0) {
    // The resolution is of the captured size: rescale to a resized file's pixels.
    const auto capture_width = positive("Exif:PixelXDimension");
    const double resize = capture_width ? spec.width / *capture_width : 1.0;
    out->focal_plane_px_per_mm = *resolution / mm_per_unit * resize;
  }
  auto accept = [&](double focal_px, const char* source) {
    const double fov = FieldOfViewDeg(focal_px, spec.width, spec.height);
    if (fov >= options.min_fov_deg && fov <= options.max_fov_deg) {
      out->focal_px = focal_px;
      out->focal_source = source;
      return true;
    }
    out->notes.push_back(std::string(source) + ": focal " + std::to_string(focal_px) +
                         " px gives a field of view of " + std::to_string(fov) +
                         " deg, outside the pinhole range: not used");
    return false;
  };
  if (out->focal_35mm &&
      accept(FocalPxFrom35mm(*out->focal_35mm, spec.width, spec.height), "exif:35mm")) {
    return;
  }
  if (out->focal_mm && out->focal_plane_px_per_mm) {
    accept(*out->focal_mm * *out->focal_plane_px_per_mm, "exif:focal-plane");
  }
}

// ReadImageMetadata's work on the file's bytes and OIIO's header of it.
IoStatus ParseMetadata(const ByteSource& bytes, const std::string& format,
                       const OIIO::ImageSpec& spec, const MetadataOptions& options,
                       ImageMetadata* metadata) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    return IoStatus::Error("MetadataOptions: " + problem);
  }
  *metadata = ImageMetadata();
  RawBlocks raw;
  if (format == "jpeg") ReadJpegBlocks(bytes, &raw);
  if (format == "heif") ReadHeifExif(bytes, &raw);
  const ExifExtras extras = ReadExifBlock(raw.exif);

  const int orientation = spec.get_int_attribute("Orientation", 1);
  metadata->sensor_orientation = orientation >= 1 && orientation <= 8 ? orientation : 1;
  // The HEIF decoder applies the file's rotation itself and OIIO drops the tag: take EXIF's.
  if (format == "heif" && extras.orientation) metadata->sensor_orientation = *extras.orientation;

  FindGravity(spec, raw, extras, metadata);
  FindFocal(spec, options, metadata);
  return IoStatus::Ok();
}

}  // namespace

std::string MetadataOptions::Check() const {
  if (!(min_fov_deg > 0 && min_fov_deg < max_fov_deg && max_fov_deg < 180)) {
    return "need 0 < min_fov_deg < max_fov_deg < 180, got " + std::to_string(min_fov_deg) + ", " +
           std::to_string(max_fov_deg);
  }
  return "";
}

Vec3 GravityFromRollPitchDeg(double roll_deg, double pitch_deg) {
  return GravityFromAlignment(AlignmentFromRollPitch(roll_deg * kDegToRad, pitch_deg * kDegToRad));
}

Vec3 GravityFromPix4dDeg(double roll_deg, double pitch_deg) {
  // g_body = (Ry(p) Rx(r))^T [0, 0, 1] = [-sin p, sin r cos p, cos r cos p]; camera x = body y,
  // y = -body x, z = body z.
  const double r = roll_deg * kDegToRad, p = pitch_deg * kDegToRad;
  return Vec3(std::sin(r) * std::cos(p), std::sin(p), std::cos(r) * std::cos(p));
}

std::optional<Vec3> GravityFromAppleAcceleration(const Vec3& acceleration_g) {
  const Vec3 gravity(-acceleration_g.y(), -acceleration_g.x(), -acceleration_g.z());
  if (!gravity.allFinite() || !(gravity.norm() > 0)) return std::nullopt;
  return gravity.normalized();
}

double FocalPxFrom35mm(double focal_35mm, int width, int height) {
  const double full_frame_diagonal_mm = std::hypot(36.0, 24.0);
  return focal_35mm / full_frame_diagonal_mm * std::hypot(width, height);
}

IoStatus ReadImageMetadata(const fs::path& path, const MetadataOptions& options,
                           ImageMetadata* metadata) {
  OpenedImage opened;
  if (const IoStatus s = OpenImage(path, &opened); !s.ok) return s;
  return ReadImageMetadata(opened, options, metadata);
}

IoStatus ReadImageMetadata(const OpenedImage& image, const MetadataOptions& options,
                           ImageMetadata* metadata) {
  if (!image.input) return IoStatus::Error(image.path.string() + ": not open");
  std::error_code ec;
  const uint64_t file_size = fs::file_size(image.path, ec);
  std::ifstream file(image.path, std::ios::binary);
  // An unreadable file still has OIIO's attributes.
  const ByteSource bytes = !ec && file ? ByteSource(&file, file_size) : ByteSource("");
  return ParseMetadata(bytes, image.input->format_name(), image.input->spec(), options, metadata);
}

IoStatus ParseImageMetadata(std::string_view file_bytes, const std::string& format,
                            const OIIO::ImageSpec& spec, const MetadataOptions& options,
                            ImageMetadata* metadata) {
  return ParseMetadata(ByteSource(file_bytes), format, spec, options, metadata);
}

}  // namespace plumb::io
