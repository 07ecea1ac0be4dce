// The marker segments of a JPEG file's header, from SOI up to the first scan, found as libjpeg
// finds them: after each segment, bytes up to the next marker are skipped.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace plumb::io {

struct JpegSegment {
  uint8_t marker = 0;      // The byte after 0xFF: 0xE1 is APP1, 0xFE is COM.
  uint64_t offset = 0;     // Of the marker's 0xFF in the file [bytes].
  std::string payload;     // The bytes after the length field.
  bool truncated = false;  // The file ends inside the payload: it holds what there is.
};

// Reads bytes [offset, offset + size) of the file into *out, fewer where the file ends.
using ReadBytes = std::function<void(uint64_t offset, uint64_t size, std::string* out)>;

// Calls visit for each segment with a length field (not the markers that stand alone) until visit
// returns false, the scan or the end of the image begins, or the bytes stop being JPEG. Returns
// false when the file does not start with SOI (0xFF 0xD8), without calling visit.
bool ForEachJpegHeaderSegment(const ReadBytes& read,
                              const std::function<bool(const JpegSegment&)>& visit);

// Empty when every APP1, APP2 and APP13 payload holds its NUL-terminated name (Exif, XMP, ICC,
// MPF and Photoshop segments all start with one); else which segment does not. OpenImageIO 2.4
// compares those payloads with names by strcmp, which reads past a payload without a NUL.
std::string FindUnterminatedJpegName(const ReadBytes& read);

}  // namespace plumb::io
