#include "lib/io/image.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "lib/io/atomic_file.h"

namespace plumb::io {
namespace {

namespace fs = std::filesystem;

class ImageIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("plumb_image_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Files in dir_ other than the expected ones (left-over temporaries).
  int CountFiles() const {
    int n = 0;
    for (const auto& entry : fs::directory_iterator(dir_)) n += entry.is_regular_file();
    return n;
  }

  fs::path dir_;
};

// A smooth RGB test image, values in [0, peak], distinct per channel (to catch channel swaps).
cv::Mat Gradient(int width, int height, float peak) {
  cv::Mat image(height, width, CV_32FC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3f>(y, x) = cv::Vec3f(peak * x / (width - 1), peak * y / (height - 1),
                                            peak * (0.25f + 0.5f * (x + y) / (width + height)));
    }
  }
  return image;
}

double MaxAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  double max_diff = 0;
  const cv::Mat diff = cv::abs(a - b);
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  return max_diff;
}

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  const cv::Scalar mean = cv::mean(cv::abs(a - b));
  return (mean[0] + mean[1] + mean[2]) / 3.0;
}

TEST_F(ImageIoTest, RoundTripsEveryFormat) {
  const cv::Mat image = Gradient(64, 48, 1.0f);
  struct Case {
    const char* name;
    double max_error;
    double mean_error;
  };
  for (const Case& c :
       {Case{"a.png", 0.5 / 255 + 1e-6, 0.3 / 255}, Case{"a.tif", 0.5 / 65535 + 1e-7, 0.3 / 65535},
        Case{"a.jpg", 0.06, 0.01}, Case{"a.exr", 1e-3, 3e-4}}) {
    const fs::path path = dir_ / c.name;
    const IoStatus written = WriteImage(path, image, WriteOptions());
    ASSERT_TRUE(written.ok) << written.error;
    LoadedImage loaded;
    const IoStatus read = LoadImage(path, LoadOptions(), &loaded);
    ASSERT_TRUE(read.ok) << read.error;
    EXPECT_EQ(loaded.info.width, 64);
    EXPECT_EQ(loaded.info.height, 48);
    EXPECT_EQ(loaded.scale, 1.0);
    ASSERT_EQ(loaded.pixels.type(), CV_32FC3) << c.name;
    EXPECT_LE(MaxAbsDiff(loaded.pixels, image), c.max_error) << c.name;
    EXPECT_LE(MeanAbsDiff(loaded.pixels, image), c.mean_error) << c.name;
  }
}

TEST_F(ImageIoTest, ExrKeepsValuesAboveOneIntegerFormatsClamp) {
  const cv::Mat image = Gradient(32, 16, 4.0f);
  ASSERT_TRUE(WriteImage(dir_ / "hdr.exr", image, WriteOptions()).ok);
  ASSERT_TRUE(WriteImage(dir_ / "ldr.png", image, WriteOptions()).ok);
  LoadedImage hdr, ldr;
  ASSERT_TRUE(LoadImage(dir_ / "hdr.exr", LoadOptions(), &hdr).ok);
  ASSERT_TRUE(LoadImage(dir_ / "ldr.png", LoadOptions(), &ldr).ok);
  EXPECT_TRUE(hdr.info.is_float);
  EXPECT_FALSE(ldr.info.is_float);
  double hdr_max = 0, ldr_max = 0;
  cv::minMaxLoc(hdr.pixels.reshape(1), nullptr, &hdr_max);
  cv::minMaxLoc(ldr.pixels.reshape(1), nullptr, &ldr_max);
  EXPECT_NEAR(hdr_max, 4.0, 4e-3);
  EXPECT_FLOAT_EQ(ldr_max, 1.0f);
  // Half float: relative error below 2^-11.
  cv::Mat relative;
  cv::divide(cv::abs(hdr.pixels - image), image + cv::Scalar::all(1e-3), relative);
  double worst = 0;
  cv::minMaxLoc(relative.reshape(1), nullptr, &worst);
  EXPECT_LT(worst, 1e-3);
}

TEST_F(ImageIoTest, GreyAnd16BitPng) {
  cv::Mat grey(20, 30, CV_32FC1);
  for (int y = 0; y < grey.rows; ++y) {
    for (int x = 0; x < grey.cols; ++x) grey.at<float>(y, x) = (x * 37 + y * 11) % 1000 / 999.0f;
  }
  WriteOptions options;
  options.png_16bit = true;
  ASSERT_TRUE(WriteImage(dir_ / "g16.png", grey, options).ok);
  LoadedImage loaded;
  ASSERT_TRUE(LoadImage(dir_ / "g16.png", LoadOptions(), &loaded).ok);
  ASSERT_EQ(loaded.pixels.type(), CV_32FC1);
  EXPECT_EQ(loaded.info.channels, 1);
  EXPECT_LE(MaxAbsDiff(loaded.pixels, grey), 0.5 / 65535 + 1e-7);
}

TEST_F(ImageIoTest, WorkScaleDownscalesWithAreaAveragingAndRecordsIt) {
  // A one-pixel checker averages to grey at half size (no aliasing).
  cv::Mat checker(64, 128, CV_32FC3);
  for (int y = 0; y < checker.rows; ++y) {
    for (int x = 0; x < checker.cols; ++x) {
      checker.at<cv::Vec3f>(y, x) = cv::Vec3f::all((x + y) % 2 ? 1.0f : 0.0f);
    }
  }
  ASSERT_TRUE(WriteImage(dir_ / "checker.png", checker, WriteOptions()).ok);
  LoadOptions options;
  options.scale = 0.5;
  LoadedImage half;
  ASSERT_TRUE(LoadImage(dir_ / "checker.png", options, &half).ok);
  EXPECT_EQ(half.pixels.cols, 64);
  EXPECT_EQ(half.pixels.rows, 32);
  EXPECT_EQ(half.info.width, 128);
  EXPECT_EQ(half.info.height, 64);
  EXPECT_DOUBLE_EQ(half.scale, 0.5);
  EXPECT_LE(MaxAbsDiff(half.pixels, cv::Mat(32, 64, CV_32FC3, cv::Scalar::all(0.5))), 0.01);

  options.scale = 1.0;
  options.max_dimension = 32;
  LoadedImage small;
  ASSERT_TRUE(LoadImage(dir_ / "checker.png", options, &small).ok);
  EXPECT_EQ(small.pixels.cols, 32);
  EXPECT_EQ(small.pixels.rows, 16);
  EXPECT_DOUBLE_EQ(small.scale, 0.25);
}

TEST_F(ImageIoTest, RefusesToOverwriteUnlessAsked) {
  const fs::path path = dir_ / "once.png";
  ASSERT_TRUE(WriteImage(path, Gradient(8, 8, 1.0f), WriteOptions()).ok);
  const IoStatus again = WriteImage(path, Gradient(8, 8, 0.5f), WriteOptions());
  EXPECT_FALSE(again.ok);
  EXPECT_NE(again.error.find(path.string()), std::string::npos) << again.error;
  EXPECT_NE(again.error.find("exists"), std::string::npos) << again.error;
  LoadedImage loaded;
  ASSERT_TRUE(LoadImage(path, LoadOptions(), &loaded).ok);
  EXPECT_LE(MaxAbsDiff(loaded.pixels, Gradient(8, 8, 1.0f)), 0.5 / 255 + 1e-6);  // Unchanged.
  EXPECT_EQ(CountFiles(), 1);  // No temporary left behind.

  WriteOptions overwrite;
  overwrite.overwrite = true;
  ASSERT_TRUE(WriteImage(path, Gradient(8, 8, 0.5f), overwrite).ok);
  ASSERT_TRUE(LoadImage(path, LoadOptions(), &loaded).ok);
  EXPECT_LE(MaxAbsDiff(loaded.pixels, Gradient(8, 8, 0.5f)), 0.5 / 255 + 1e-6);
  EXPECT_EQ(CountFiles(), 1);
}

TEST_F(ImageIoTest, FailedWriteLeavesNoFile) {
  const fs::path missing_dir = dir_ / "missing";
  const IoStatus status = WriteImage(missing_dir / "x.jpg", Gradient(8, 8, 1.0f), WriteOptions());
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.error.find((missing_dir / "x.jpg").string()), std::string::npos) << status.error;
  EXPECT_FALSE(fs::exists(missing_dir));
  EXPECT_EQ(CountFiles(), 0);

  const IoStatus bad_ext = WriteImage(dir_ / "x.bmpx", Gradient(8, 8, 1.0f), WriteOptions());
  EXPECT_FALSE(bad_ext.ok);
  EXPECT_NE(bad_ext.error.find("unsupported output extension"), std::string::npos);
  const IoStatus bad_type = WriteImage(dir_ / "x.png", cv::Mat(4, 4, CV_64FC3), WriteOptions());
  EXPECT_FALSE(bad_type.ok);
  WriteOptions bad_quality;
  bad_quality.jpeg_quality = 0;
  EXPECT_FALSE(WriteImage(dir_ / "x.jpg", Gradient(8, 8, 1.0f), bad_quality).ok);
  EXPECT_EQ(CountFiles(), 0);
}

TEST_F(ImageIoTest, UnreadableFilesNameTheFile) {
  LoadedImage image;
  const IoStatus missing = LoadImage(dir_ / "nope.jpg", LoadOptions(), &image);
  EXPECT_FALSE(missing.ok);
  EXPECT_NE(missing.error.find((dir_ / "nope.jpg").string()), std::string::npos);
  EXPECT_NE(missing.error.find("no such file"), std::string::npos);

  std::ofstream(dir_ / "text.jpg") << "this is not a JPEG";
  const IoStatus garbage = LoadImage(dir_ / "text.jpg", LoadOptions(), &image);
  EXPECT_FALSE(garbage.ok);
  EXPECT_NE(garbage.error.find((dir_ / "text.jpg").string()), std::string::npos) << garbage.error;

  ImageInfo info;
  EXPECT_FALSE(ReadImageInfo(dir_ / "text.jpg", &info).ok);
  LoadOptions bad;
  bad.scale = 1.5;
  EXPECT_FALSE(bad.Check().empty());
  EXPECT_FALSE(LoadImage(dir_ / "text.jpg", bad, &image).ok);
}

// Bytes between header segments (some writers leave them) make libjpeg warn but touch no pixel:
// the file loads as the clean one does. libjpeg reports only the first warning, so damage behind
// such bytes (here the file is cut) must still be found and named.
TEST_F(ImageIoTest, StrayBytesBetweenJpegHeaderSegmentsLoadDamageBehindThemDoesNot) {
  const fs::path clean_path = dir_ / "clean.jpg";
  ASSERT_TRUE(WriteImage(clean_path, Gradient(64, 48, 1.0f), WriteOptions()).ok);
  std::string bytes;
  ASSERT_TRUE(ReadTextFile(clean_path, &bytes).ok);
  const size_t tables = bytes.find("\xFF\xDB"), scan = bytes.find("\xFF\xDA");
  ASSERT_NE(tables, std::string::npos);
  ASSERT_NE(scan, std::string::npos);
  ASSERT_LT(tables, scan);
  const std::string stray = bytes.substr(0, tables) + "pad" + bytes.substr(tables, scan - tables) +
                            std::string("\0\xFF\xFF", 3) + bytes.substr(scan);
  const fs::path stray_path = dir_ / "stray.jpg", cut_path = dir_ / "stray_cut.jpg";
  std::ofstream(stray_path, std::ios::binary) << stray;
  const size_t stray_scan = stray.find("\xFF\xDA");  // Cut in the middle of the scan.
  std::ofstream(cut_path, std::ios::binary)
      << stray.substr(0, stray_scan + (stray.size() - stray_scan) / 2);

  LoadedImage clean, padded, cut;
  ASSERT_TRUE(LoadImage(clean_path, LoadOptions(), &clean).ok);
  const IoStatus s = LoadImage(stray_path, LoadOptions(), &padded);
  ASSERT_TRUE(s.ok) << s.error;
  EXPECT_EQ(MaxAbsDiff(padded.pixels, clean.pixels), 0.0);
  const IoStatus damaged = LoadImage(cut_path, LoadOptions(), &cut);
  EXPECT_FALSE(damaged.ok);
  EXPECT_NE(damaged.error.find(cut_path.string()), std::string::npos) << damaged.error;
  EXPECT_NE(damaged.error.find("Premature end of JPEG file"), std::string::npos) << damaged.error;
}

// One open serves the header and the pixels: the same as LoadImage by path, and the file is closed
// (input released) once loaded; loading again from it is an error naming the file.
TEST_F(ImageIoTest, OpenOnceThenLoad) {
  const cv::Mat pixels = Gradient(40, 30, 1.0f);
  ASSERT_TRUE(WriteImage(dir_ / "g.png", pixels, WriteOptions()).ok);
  OpenedImage opened;
  ASSERT_TRUE(OpenImage(dir_ / "g.png", &opened).ok);
  EXPECT_EQ(opened.info.width, 40);
  EXPECT_EQ(opened.info.height, 30);
  EXPECT_EQ(opened.info.format, "png");
  ASSERT_NE(opened.input, nullptr);
  LoadedImage once, by_path;
  ASSERT_TRUE(LoadImage(&opened, LoadOptions(), &once).ok);
  EXPECT_EQ(opened.input, nullptr);
  ASSERT_TRUE(LoadImage(dir_ / "g.png", LoadOptions(), &by_path).ok);
  EXPECT_EQ(cv::norm(once.pixels, by_path.pixels, cv::NORM_INF), 0.0);
  const IoStatus again = LoadImage(&opened, LoadOptions(), &once);
  EXPECT_FALSE(again.ok);
  EXPECT_NE(again.error.find("g.png"), std::string::npos) << again.error;
  EXPECT_FALSE(OpenImage(dir_ / "nope.png", &opened).ok);
}

// A 16-bit grey TIFF or JPEG written by OIIO with an EXIF orientation tag, pixels as stored.
void WriteOriented(const fs::path& path, const cv::Mat& stored_u16, int orientation) {
  OIIO::ImageSpec spec(stored_u16.cols, stored_u16.rows, 1,
                       path.extension() == ".jpg" ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
  spec.attribute("Orientation", orientation);
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out && out->open(path.string(), spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, stored_u16.data, OIIO::AutoStride,
                               static_cast<OIIO::stride_t>(stored_u16.step[0])));
  out->close();
}

// Where EXIF puts stored pixel (column c, row r) of a w x h image for display: the tag names the
// side where stored row 0 and column 0 end up (1: top/left, 2: top/right, 3: bottom/right,
// 4: bottom/left, 5: left/top, 6: right/top, 7: right/bottom, 8: left/bottom).
cv::Point DisplayedAt(int orientation, int c, int r, int w, int h) {
  switch (orientation) {
    case 2:
      return {w - 1 - c, r};
    case 3:
      return {w - 1 - c, h - 1 - r};
    case 4:
      return {c, h - 1 - r};
    case 5:
      return {r, c};
    case 6:
      return {h - 1 - r, c};
    case 7:
      return {h - 1 - r, w - 1 - c};
    case 8:
      return {r, w - 1 - c};
    default:
      return {c, r};
  }
}

TEST_F(ImageIoTest, ExifOrientationTurnsPixelsAndSize) {
  const int w = 5, h = 3;  // Asymmetric: every mapping gives a different picture.
  cv::Mat stored(h, w, CV_16UC1);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c)
      stored.at<uint16_t>(r, c) = static_cast<uint16_t>(1000 * (1 + c + 10 * r));
  }
  for (int orientation = 1; orientation <= 8; ++orientation) {
    SCOPED_TRACE(orientation);
    const fs::path path = dir_ / (std::to_string(orientation) + "_o.tif");
    WriteOriented(path, stored, orientation);
    const bool swapped = orientation >= 5;
    ImageInfo info;
    ASSERT_TRUE(ReadImageInfo(path, &info).ok);
    EXPECT_EQ(info.orientation, orientation);
    EXPECT_EQ(info.width, swapped ? h : w);
    EXPECT_EQ(info.height, swapped ? w : h);
    LoadedImage loaded;
    ASSERT_TRUE(LoadImage(path, LoadOptions(), &loaded).ok);
    ASSERT_EQ(loaded.pixels.cols, info.width);
    ASSERT_EQ(loaded.pixels.rows, info.height);
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        const cv::Point at = DisplayedAt(orientation, c, r, w, h);
        EXPECT_NEAR(loaded.pixels.at<float>(at) * 65535.0, stored.at<uint16_t>(r, c), 1e-2)
            << "stored (" << c << ", " << r << ")";
      }
    }
  }
}

TEST_F(ImageIoTest, OrientationMatrixMovesRaysWithThePixels) {
  // A ray through stored pixel p, turned by OrientationDisplayFromStored, goes through the pixel
  // where LoadImage put p (centred coordinates, any focal).
  const int w = 7, h = 4, c = 5, r = 1;
  const double focal = 3.0;
  cv::Mat stored(h, w, CV_16UC1, cv::Scalar(0));
  stored.at<uint16_t>(r, c) = 65535;
  const Vec3 ray_stored(c - (w - 1) / 2.0, r - (h - 1) / 2.0, focal);
  for (int orientation = 1; orientation <= 8; ++orientation) {
    SCOPED_TRACE(orientation);
    const fs::path path = dir_ / (std::to_string(orientation) + "_dot.tif");
    WriteOriented(path, stored, orientation);
    LoadedImage loaded;
    ASSERT_TRUE(LoadImage(path, LoadOptions(), &loaded).ok);
    cv::Point brightest;
    cv::minMaxLoc(loaded.pixels, nullptr, nullptr, nullptr, &brightest);
    const Vec3 ray_display = OrientationDisplayFromStored(orientation) * ray_stored;
    EXPECT_NEAR(ray_display.x(), brightest.x - (loaded.pixels.cols - 1) / 2.0, 1e-12);
    EXPECT_NEAR(ray_display.y(), brightest.y - (loaded.pixels.rows - 1) / 2.0, 1e-12);
    EXPECT_EQ(ray_display.z(), focal);
    EXPECT_NEAR(std::abs(OrientationDisplayFromStored(orientation).determinant()), 1.0, 1e-12);
  }
  EXPECT_TRUE(OrientationDisplayFromStored(0).isIdentity());
  EXPECT_TRUE(OrientationDisplayFromStored(9).isIdentity());
}

TEST_F(ImageIoTest, OrientationWithWorkScaleAndJpeg) {
  cv::Mat stored(40, 100, CV_16UC1);
  for (int r = 0; r < stored.rows; ++r) {
    for (int c = 0; c < stored.cols; ++c)
      stored.at<uint16_t>(r, c) = static_cast<uint16_t>(600 * c);
  }
  const fs::path path = dir_ / "turned.jpg";
  WriteOriented(path, stored, 6);
  LoadOptions options;
  options.scale = 0.5;
  LoadedImage loaded;
  ASSERT_TRUE(LoadImage(path, options, &loaded).ok);
  EXPECT_EQ(loaded.info.orientation, 6);
  EXPECT_EQ(loaded.info.width, 40);
  EXPECT_EQ(loaded.info.height, 100);
  EXPECT_EQ(loaded.pixels.cols, 20);
  EXPECT_EQ(loaded.pixels.rows, 50);
  EXPECT_DOUBLE_EQ(loaded.scale, 0.5);
  // Stored columns brighten to the right; turned 90 degrees clockwise they brighten downwards.
  const double top = cv::mean(loaded.pixels.row(2))[0], bottom = cv::mean(loaded.pixels.row(47))[0];
  EXPECT_GT(bottom, top + 0.5);
}

TEST_F(ImageIoTest, ReadsTheSharedPanoramaHeaderAndPixels) {
  const fs::path path = "../shared/data/equirect/pannellum_examplepano.jpg";
  if (!fs::exists(path)) GTEST_SKIP() << path << " not found (run from the project root)";
  ImageInfo info;
  ASSERT_TRUE(ReadImageInfo(path, &info).ok);
  EXPECT_EQ(info.width, 4096);
  EXPECT_EQ(info.height, 2048);
  EXPECT_EQ(info.format, "jpeg");
  LoadOptions options;
  options.scale = 0.125;
  LoadedImage image;
  ASSERT_TRUE(LoadImage(path, options, &image).ok);
  EXPECT_EQ(image.pixels.cols, 512);
  EXPECT_EQ(image.pixels.rows, 256);
  // A sky-blue top: blue above red, in RGB order.
  const cv::Scalar top = cv::mean(image.pixels(cv::Rect(0, 0, 512, 20)));
  EXPECT_GT(top[2], top[0]);
}

// OpenImageIO 2.4 fills a table the first time a process decodes an ICC profile, without a lock
// (its issue 3756): JPEGs with profiles (here the common sRGB one of a real sequence) opened at
// once by the pipeline's workers crashed or hung plumb in about one run of three. Every child
// process below meets that first time, forked before this process opened any image (ctest runs each
// test in a process of its own).
TEST_F(ImageIoTest, FirstOpensFromSeveralThreadsAreSafe) {
  const fs::path folder = "../shared/data/sequences/daeyun_hill_ledge_pier_uttower/ledge";
  if (!fs::exists(folder)) GTEST_SKIP() << folder << " not found (run from the project root)";
  const std::vector<fs::path> files = {folder / "1.JPG", folder / "2.JPG", folder / "3.JPG"};
  constexpr int kChildren = 24, kThreads = 4;
  for (int child = 0; child < kChildren; ++child) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      alarm(60);  // A hang fails the child as well.
      std::atomic<int> failures{0};
      std::vector<std::thread> threads;
      for (int t = 0; t < kThreads; ++t) {
        threads.emplace_back([&, t] {
          OpenedImage opened;
          if (!OpenImage(files[t % files.size()], &opened).ok || opened.info.width != 640)
            ++failures;
        });
      }
      for (std::thread& thread : threads) thread.join();
      _exit(failures == 0 ? 0 : 1);
    }
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "child " << child << ": "
        << (WIFSIGNALED(status) ? strsignal(WTERMSIG(status)) : "an open failed");
  }
}

}  // namespace
}  // namespace plumb::io
