// The marker segments of a JPEG file's header, from SOI up to the first scan (or, where libjpeg
// reads the whole file, up to EOI), found as libjpeg finds them: after each segment, bytes up to
// the next marker are skipped.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace plumb::io {

struct JpegSegment {
  uint8_t marker = 0;      // The byte after 0xFF: 0xE1 is APP1, 0xFE is COM.
  uint64_t offset = 0;     // Of the marker's 0xFF in the file [bytes].
  std::string payload;     // The bytes after the length field.
  bool truncated = false;  // The file ends inside the payload: it holds what there is.
};

// Reads bytes [offset, offset + size) of the file into *out, fewer where the file ends.
using ReadBytes = std::function<void(uint64_t offset, uint64_t size, std::string* out)>;
// Reads from bytes held in memory (which must outlive the reader).
ReadBytes FromBytes(const std::string& bytes);

// Calls visit for each segment with a length field (not the markers that stand alone) until visit
// returns false, the scan or the end of the image begins, or the bytes stop being JPEG. Returns
// false when the file does not start with SOI (0xFF 0xD8), without calling visit.
bool ForEachJpegHeaderSegment(const ReadBytes& read,
                              const std::function<bool(const JpegSegment&)>& visit);

// The same, going on past the first scan where libjpeg takes in the whole file when decompression
// starts (a progressive frame, or a first scan without every component), so that the segments
// between and after the scans (SOS included) are visited too, up to EOI.
bool ForEachJpegSegmentLibjpegReads(const ReadBytes& read,
                                    const std::function<bool(const JpegSegment&)>& visit);

// Bytes that belong to no segment, which libjpeg discards before a marker of the header (the first
// scan's SOS included), warning "Corrupt JPEG data: N extraneous bytes before marker 0xXX" with
// count N. They precede all pixel data, so the image decodes intact; but libjpeg reports only the
// first warning of a decode, so one of these hides any later one.
struct JpegStrayBytes {
  uint8_t marker = 0;  // The marker they precede.
  uint64_t count = 0;  // As libjpeg counts them (each byte but fill 0xFF before the marker).
  uint64_t begin = 0;  // [begin, end): the run with that fill, up to the marker's last 0xFF.
  uint64_t end = 0;
};
// Every such run in file order; empty for a clean header or a file that is no JPEG.
std::vector<JpegStrayBytes> FindJpegHeaderStrayBytes(const ReadBytes& read);

// Empty when every APP1, APP2 and APP13 payload libjpeg reads holds its NUL-terminated name (Exif,
// XMP, ICC, MPF and Photoshop segments all start with one); else which segment does not.
// OpenImageIO 2.4 compares those payloads with names by strcmp, which reads past a payload without
// a NUL.
std::string FindUnterminatedJpegName(const ReadBytes& read);

}  // namespace plumb::io
