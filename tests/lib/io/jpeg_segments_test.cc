#include "lib/io/jpeg_segments.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "lib/io/image.h"
#include "tests/support/temp_dir.h"

namespace plumb::io {
namespace {

namespace fs = std::filesystem;

// One segment: marker, big-endian length (payload + 2), payload.
std::string Segment(uint8_t marker, const std::string& payload) {
  const size_t length = payload.size() + 2;
  return std::string{'\xFF', static_cast<char>(marker), static_cast<char>(length >> 8),
                     static_cast<char>(length & 0xFF)} +
         payload;
}

const std::string kSoi("\xFF\xD8", 2);
const std::string kExif("Exif\0\0MM", 8);

std::vector<JpegSegment> Segments(const std::string& bytes, bool* is_jpeg = nullptr) {
  std::vector<JpegSegment> segments;
  const bool jpeg = ForEachJpegHeaderSegment(FromBytes(bytes), [&](const JpegSegment& s) {
    segments.push_back(s);
    return true;
  });
  if (is_jpeg != nullptr) *is_jpeg = jpeg;
  return segments;
}

TEST(JpegSegmentsTest, SegmentsComeInFileOrderUpToTheScan) {
  const std::string app0 = Segment(0xE0, std::string("JFIF\0", 5));
  const std::string app1 = Segment(0xE1, kExif);
  const std::string dqt = Segment(0xDB, std::string(65, '\x01'));
  const std::string file = kSoi + app0 + app1 + dqt + Segment(0xDA, "scan") + Segment(0xFE, "x");
  const std::vector<JpegSegment> segments = Segments(file);
  ASSERT_EQ(segments.size(), 3u);
  EXPECT_EQ(segments[0].marker, 0xE0);
  EXPECT_EQ(segments[0].offset, 2u);
  EXPECT_EQ(segments[1].marker, 0xE1);
  EXPECT_EQ(segments[1].offset, 2u + app0.size());
  EXPECT_EQ(segments[1].payload, kExif);
  EXPECT_EQ(segments[2].marker, 0xDB);
  EXPECT_EQ(segments[2].payload.size(), 65u);
  for (const JpegSegment& s : segments) EXPECT_FALSE(s.truncated);
}

// libjpeg skips stray bytes between segments, fill bytes (0xFF 0xFF ...) before a marker, and a
// stuffed 0xFF 0x00 is no marker; the standalone markers (TEM, RSTn) have no length.
TEST(JpegSegmentsTest, StrayBytesFillAndStandaloneMarkersAreSkippedAsLibjpegDoes) {
  const std::string stray = std::string("garbage\xFF\x00more", 13);
  const std::string com = Segment(0xFE, "comment");
  const std::string file = kSoi + stray + "\xFF\xFF\xFF" + com + "\xFF\x01" + "\xFF\xD3" +
                           Segment(0xE1, kExif) + "\xFF\xD9" + Segment(0xE2, "after the end");
  const std::vector<JpegSegment> segments = Segments(file);
  ASSERT_EQ(segments.size(), 2u);
  EXPECT_EQ(segments[0].marker, 0xFE);
  EXPECT_EQ(segments[0].offset, 2u + stray.size() + 3);  // At the 0xFF next to the marker byte.
  EXPECT_EQ(segments[0].payload, "comment");
  EXPECT_EQ(segments[1].marker, 0xE1);
  EXPECT_EQ(segments[1].payload, kExif);
}

// Markers found across the reader's 4096-byte chunks.
TEST(JpegSegmentsTest, AMarkerSplitAcrossReadChunksIsFound) {
  for (const size_t stray : {4093u, 4094u, 4095u, 8190u}) {
    SCOPED_TRACE(stray);
    const std::string file = kSoi + std::string(stray, 'a') + Segment(0xE1, kExif);
    const std::vector<JpegSegment> segments = Segments(file);
    ASSERT_EQ(segments.size(), 1u);
    EXPECT_EQ(segments[0].offset, 2u + stray);
    EXPECT_EQ(segments[0].payload, kExif);
  }
}

TEST(JpegSegmentsTest, APayloadCutByTheEndOfTheFileIsTruncatedAndEndsTheWalk) {
  const std::string whole = kSoi + Segment(0xE1, kExif + std::string(100, 'x'));
  const std::string file = whole.substr(0, whole.size() - 40);
  const std::vector<JpegSegment> segments = Segments(file);
  ASSERT_EQ(segments.size(), 1u);
  EXPECT_TRUE(segments[0].truncated);
  EXPECT_EQ(segments[0].payload.size(), kExif.size() + 60);
}

TEST(JpegSegmentsTest, BogusLengthsAndOtherFormatsEndTheWalk) {
  bool jpeg = true;
  EXPECT_TRUE(Segments("\x89PNG\r\n\x1A\n", &jpeg).empty());
  EXPECT_FALSE(jpeg);
  EXPECT_TRUE(Segments("", &jpeg).empty());
  EXPECT_FALSE(jpeg);
  // A length below 2 (it counts its own two bytes) stops libjpeg.
  EXPECT_TRUE(
      Segments(kSoi + std::string("\xFF\xE1\x00\x01", 4) + Segment(0xE1, kExif), &jpeg).empty());
  EXPECT_TRUE(jpeg);
}

// Counted as libjpeg's warning counts them: each byte but the fill before the marker, two for a
// stuffed 0xFF 0x00; runs after the first scan began are not the header's.
TEST(JpegSegmentsTest, StrayBytesBeforeHeaderMarkersAreCountedAsLibjpegWarns) {
  const std::string app0 = Segment(0xE0, std::string("JFIF\0", 5));
  const std::string dqt = Segment(0xDB, std::string(65, '\x01'));
  const std::string sos = Segment(0xDA, "scan");
  const std::string before_dqt("ab\xFF\xFF", 4), before_sos("\xFF\x00x", 3);
  const std::string file = kSoi + app0 + before_dqt + dqt + before_sos + sos + "junk" +
                           Segment(0xC4, "more tables") + "\xFF\xD9";
  const std::vector<JpegStrayBytes> runs = FindJpegHeaderStrayBytes(FromBytes(file));
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].marker, 0xDB);
  EXPECT_EQ(runs[0].count, 2u);  // The fill is not counted,
  EXPECT_EQ(runs[0].begin, 2u + app0.size());
  // but goes with the run, up to the marker's own 0xFF.
  EXPECT_EQ(runs[0].end, runs[0].begin + before_dqt.size());
  EXPECT_EQ(runs[1].marker, 0xDA);
  EXPECT_EQ(runs[1].count, 3u);
  EXPECT_EQ(runs[1].begin, runs[0].end + dqt.size());
  EXPECT_EQ(runs[1].end, runs[1].begin + before_sos.size());

  EXPECT_TRUE(FindJpegHeaderStrayBytes(FromBytes(kSoi + app0 + dqt + sos)).empty());
  EXPECT_TRUE(FindJpegHeaderStrayBytes(FromBytes("\x89PNG\r\n\x1A\n")).empty());
}

TEST(JpegSegmentsTest, NamedSegmentsWithoutANulAreFound) {
  // Real segments' names end in a NUL: Exif, XMP, ICC profile, Photoshop.
  const std::string good = kSoi + Segment(0xE1, kExif) +
                           Segment(0xE1, std::string("http://ns.adobe.com/xap/1.0/\0<x/>", 33)) +
                           Segment(0xE2, std::string("ICC_PROFILE\0\x01\x01", 14)) +
                           Segment(0xED, std::string("Photoshop 3.0\0", 14)) +
                           Segment(0xFE, "a comment needs none");
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(good)), "");

  const std::string app1 =
      kSoi + Segment(0xE0, std::string("JFIF\0", 5)) + Segment(0xE1, "http://ns.adobe.com666");
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(app1)),
            "its APP1 segment at byte 11 has no NUL-terminated name");
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(kSoi + Segment(0xED, ""))),
            "its APP13 segment at byte 2 has no NUL-terminated name");
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(kSoi + Segment(0xE2, "ICC_PROFILE"))),
            "its APP2 segment at byte 2 has no NUL-terminated name");
  // Cut before its NUL by the end of the file: libjpeg pads the payload, still without one.
  const std::string cut = kSoi + Segment(0xE1, kExif);
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(cut.substr(0, cut.size() - 4))),
            "its APP1 segment at byte 2 has no NUL-terminated name");
}

// A frame of three components (SOF marker given) and a first scan of scan_components, scan data
// with a stuffed 0xFF and a restart marker, then an APP2 without a NUL and the end of the image.
std::string UnterminatedApp2AfterTheFirstScan(uint8_t frame_marker, int scan_components) {
  const std::string frame =
      Segment(frame_marker, std::string("\x08\0\x10\0\x10\x03", 6) +
                                std::string("\x01\x11\0\x02\x11\0\x03\x11\0", 9));
  std::string scan(1, static_cast<char>(scan_components));
  for (int c = 1; c <= scan_components; ++c) scan += std::string{static_cast<char>(c), '\0'};
  scan += std::string("\0\x3F\0", 3);
  const std::string data("\x12\xFF\x00\x34\xFF\xD0\x56", 7);
  return kSoi + frame + Segment(0xDA, scan) + data + Segment(0xE2, "ICC_PRO") + "\xFF\xD9";
}

// libjpeg takes in the whole file when decompression starts if there are several scans, and
// OpenImageIO then compares the names of the APP2 segments it met between and after them.
TEST(JpegSegmentsTest, NamedSegmentsAfterTheFirstScanCountWhereLibjpegReadsThem) {
  const std::string problem = "its APP2 segment at byte 42 has no NUL-terminated name";
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(UnterminatedApp2AfterTheFirstScan(0xC2, 3))),
            problem);  // Progressive.
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(UnterminatedApp2AfterTheFirstScan(0xC0, 1))),
            "its APP2 segment at byte 38 has no NUL-terminated name");  // One component a scan.
  // One interleaved baseline scan: libjpeg stops at it, and so does the header walk.
  const std::string single = UnterminatedApp2AfterTheFirstScan(0xC0, 3);
  EXPECT_EQ(FindUnterminatedJpegName(FromBytes(single)), "");
  std::vector<uint8_t> markers;
  ForEachJpegSegmentLibjpegReads(FromBytes(UnterminatedApp2AfterTheFirstScan(0xC2, 3)),
                                 [&markers](const JpegSegment& s) {
                                   markers.push_back(s.marker);
                                   return true;
                                 });
  EXPECT_EQ(markers, (std::vector<uint8_t>{0xC2, 0xDA, 0xE2}));
}

// No real photo is refused: every JPEG sample of ../shared/data/metadata passes.
TEST(JpegSegmentsTest, RealCameraFilesHaveTheirNamesTerminated) {
  const fs::path root = "../shared/data/metadata";
  if (!fs::is_directory(root)) GTEST_SKIP() << root << " not found";
  int jpegs = 0;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(root)) {
    const std::string bytes = testing::ReadTextFile(entry.path());
    if (bytes.rfind(kSoi, 0) != 0) continue;
    ++jpegs;
    SCOPED_TRACE(entry.path().string());
    EXPECT_EQ(FindUnterminatedJpegName(FromBytes(bytes)), "");
    int app1 = 0;
    ForEachJpegHeaderSegment(FromBytes(bytes), [&app1](const JpegSegment& s) {
      app1 += s.marker == 0xE1;
      return true;
    });
    EXPECT_GE(app1, 1);  // Each has EXIF or XMP.
  }
  EXPECT_GE(jpegs, 5);
}

class JpegGuardTest : public testing::TempDirTest {};

// The input on which OpenImageIO's JPEG reader ran strcmp past an APP1 payload (image_fuzz) is
// refused before OpenImageIO sees it, whatever the file's name.
TEST_F(JpegGuardTest, LoadingRefusesAnUnterminatedNameBeforeOpenImageIoReadsIt) {
  const std::string bytes =
      testing::ReadTextFile("tests/lib/io/fuzz_regressions/image-oiio-jpeg-marker-strcmp-overflow");
  ASSERT_FALSE(bytes.empty());
  for (const char* name : {"photo.jpg", "photo.png"}) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << bytes;
    LoadedImage image;
    const IoStatus status = LoadImage(path, LoadOptions(), &image);
    EXPECT_FALSE(status.ok);
    EXPECT_EQ(status.error, path.string() +
                                ": malformed JPEG: its APP1 segment at byte 2 has no "
                                "NUL-terminated name");
  }
}

}  // namespace
}  // namespace plumb::io
