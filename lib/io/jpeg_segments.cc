#include "lib/io/jpeg_segments.h"

#include <algorithm>

namespace plumb::io {

namespace {

constexpr uint8_t kStartOfImage = 0xD8, kEndOfImage = 0xD9, kStartOfScan = 0xDA;

// Markers without a length field: TEM and the restart markers.
bool StandsAlone(uint8_t marker) { return marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7); }

// The next marker at or after pos, as libjpeg's next_marker finds it: any bytes up to a 0xFF, any
// fill 0xFF after it, and a 0xFF followed by 0 (a stuffed data byte) is not a marker. Sets *marker,
// *at (the offset of its last 0xFF) and *discarded, what libjpeg counts as extraneous on the way
// (each byte but the fill, so two for a stuffed pair); false at the end of the file.
bool NextMarker(const ReadBytes& read, uint64_t pos, uint8_t* marker, uint64_t* at,
                uint64_t* discarded) {
  constexpr uint64_t kChunk = 4096;
  std::string chunk;
  bool after_ff = false;
  *discarded = 0;
  for (uint64_t begin = pos;; begin += kChunk) {
    read(begin, kChunk, &chunk);
    if (chunk.empty()) return false;
    for (size_t k = 0; k < chunk.size(); ++k) {
      const uint8_t byte = static_cast<uint8_t>(chunk[k]);
      if (!after_ff) {
        after_ff = byte == 0xFF;
        *discarded += !after_ff;
      } else if (byte == 0) {
        after_ff = false;
        *discarded += 2;
      } else if (byte != 0xFF) {
        *marker = byte;
        *at = begin + k - 1;
        return true;
      }
    }
  }
}

// Start of frame markers: 0xC0 - 0xCF but DHT (0xC4), JPG (0xC8) and DAC (0xCC).
bool StartsFrame(uint8_t marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

// ForEachJpegHeaderSegment, which also passes to stray every run that libjpeg discards before a
// marker, up to the first scan's SOS. With through_scans, goes on past the scans where libjpeg
// takes in the whole file when decompression starts: a progressive frame, or a first scan without
// every component of the frame.
bool WalkHeader(const ReadBytes& read, const std::function<bool(const JpegSegment&)>& visit,
                const std::function<void(const JpegStrayBytes&)>& stray, bool through_scans) {
  std::string head;
  read(0, 2, &head);
  if (head.size() < 2 || static_cast<uint8_t>(head[0]) != 0xFF ||
      static_cast<uint8_t>(head[1]) != kStartOfImage) {
    return false;
  }
  uint64_t pos = 2, discarded = 0;
  JpegSegment segment;
  bool multiple_scans = false;
  int frame_components = 0;
  while (NextMarker(read, pos, &segment.marker, &segment.offset, &discarded)) {
    if (discarded > 0 && stray) stray({segment.marker, discarded, pos, segment.offset});
    pos = segment.offset + 2;
    if (StandsAlone(segment.marker)) continue;
    if (segment.marker == kStartOfImage || segment.marker == kEndOfImage) break;
    if (segment.marker == kStartOfScan && !through_scans) break;
    read(pos, 2, &head);
    if (head.size() < 2) break;
    const uint64_t length =
        static_cast<uint64_t>(static_cast<uint8_t>(head[0])) << 8 | static_cast<uint8_t>(head[1]);
    if (length < 2) break;  // libjpeg stops: "Bogus marker length".
    read(pos + 2, length - 2, &segment.payload);
    segment.truncated = segment.payload.size() < length - 2;
    if (!visit(segment) || segment.truncated) break;
    const std::string& p = segment.payload;
    if (StartsFrame(segment.marker) && p.size() >= 6) {
      frame_components = static_cast<uint8_t>(p[5]);
      const uint8_t type = segment.marker & 0x03;  // 2: progressive (SOF2, SOF6, SOF10, SOF14).
      multiple_scans = type == 2;
    }
    if (segment.marker == kStartOfScan && !p.empty() &&
        static_cast<uint8_t>(p[0]) < frame_components) {
      multiple_scans = true;
    }
    if (segment.marker == kStartOfScan && !multiple_scans) break;
    pos += length;
  }
  return true;
}

}  // namespace

ReadBytes FromBytes(const std::string& bytes) {
  return [&bytes](uint64_t offset, uint64_t size, std::string* out) {
    *out = offset < bytes.size() ? bytes.substr(offset, size) : "";
  };
}

bool ForEachJpegHeaderSegment(const ReadBytes& read,
                              const std::function<bool(const JpegSegment&)>& visit) {
  return WalkHeader(read, visit, nullptr, /*through_scans=*/false);
}

bool ForEachJpegSegmentLibjpegReads(const ReadBytes& read,
                                    const std::function<bool(const JpegSegment&)>& visit) {
  return WalkHeader(read, visit, nullptr, /*through_scans=*/true);
}

std::vector<JpegStrayBytes> FindJpegHeaderStrayBytes(const ReadBytes& read) {
  std::vector<JpegStrayBytes> found;
  WalkHeader(
      read, [](const JpegSegment&) { return true; },
      [&found](const JpegStrayBytes& run) { found.push_back(run); }, /*through_scans=*/false);
  return found;
}

std::string FindUnterminatedJpegName(const ReadBytes& read) {
  std::string problem;
  ForEachJpegSegmentLibjpegReads(read, [&problem](const JpegSegment& segment) {
    const bool named = segment.marker == 0xE1 || segment.marker == 0xE2 || segment.marker == 0xED;
    if (named &&
        std::find(segment.payload.begin(), segment.payload.end(), '\0') == segment.payload.end()) {
      problem = "its APP" + std::to_string(segment.marker - 0xE0) + " segment at byte " +
                std::to_string(segment.offset) + " has no NUL-terminated name";
      return false;
    }
    return true;
  });
  return problem;
}

}  // namespace plumb::io
