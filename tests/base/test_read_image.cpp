// read_image: images round-trip through write_image, and a header that announces more pixels than the decoder
// takes is refused with its size and the memory it would need, for PNG and JPEG alike.
#include <gtest/gtest.h>

#include <string>

#include "error_message.h"
#include "ragrasp/core/files.h"
#include "test_support.h"

namespace ragrasp {
namespace {

std::string be16(unsigned v) { return {static_cast<char>(v >> 8), static_cast<char>(v)}; }
std::string be32(unsigned v) { return be16(v >> 16) + be16(v & 0xFFFF); }

// The signature and IHDR of a PNG (its CRC left zero: the size is read before any decoder checks it).
std::string png_header(unsigned width, unsigned height) {
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + "IHDR" + be32(width) + be32(height) +
         std::string("\x08\x02\x00\x00\x00", 5) + be32(0);
}

// SOI, an APP0 segment to step over, then a baseline frame header (SOF0) of three components.
std::string jpeg_header(unsigned width, unsigned height) {
  const std::string app0 = "\xFF\xE0" + be16(16) + std::string("JFIF\0\x01\x01\0\0\x01\0\x01\0\0", 14);
  const std::string sof0 = "\xFF\xC0" + be16(17) + "\x08" + be16(height) + be16(width) +
                           std::string("\x03\x01\x22\x00\x02\x11\x01\x03\x11\x01", 10);
  return "\xFF\xD8" + app0 + sof0;
}

std::string message_of(const std::string& path) {
  return test::runtime_error_of([&] { read_image(path); }, "read");
}

TEST(ReadImage, RoundTripsPngAndJpeg) {
  const std::string dir = test::fresh_temp_dir("read_image", "round_trip");
  cv::Mat image(30, 50, CV_8UC3, cv::Scalar(10, 200, 90));
  for (const std::string name : {"a.png", "a.jpg"}) {
    write_image(dir + "/" + name, image);
    const cv::Mat back = read_image(dir + "/" + name);
    ASSERT_EQ(back.size(), image.size()) << name;
    EXPECT_LE(cv::norm(back, image, cv::NORM_INF), 4) << name;  // JPEG is lossy
  }
}

TEST(ReadImage, ATooLargeHeaderNamesItsSize) {
  const std::string dir = test::fresh_temp_dir("read_image", "huge");
  write_file_atomically(dir + "/huge.png", png_header(100000, 100000));
  write_file_atomically(dir + "/huge.jpg", jpeg_header(60000, 30000));
  const std::string png = message_of(dir + "/huge.png"), jpg = message_of(dir + "/huge.jpg");
  EXPECT_NE(png.find(dir + "/huge.png: 100000 x 100000 pixels"), std::string::npos) << png;
  EXPECT_NE(png.find("27.9 GiB"), std::string::npos) << png;  // 3e10 bytes
  EXPECT_NE(jpg.find(dir + "/huge.jpg: 60000 x 30000 pixels"), std::string::npos) << jpg;
  EXPECT_NE(jpg.find("5.0 GiB"), std::string::npos) << jpg;  // 5.4e9 bytes
}

TEST(ReadImage, AHeaderWithinTheLimitGoesToTheDecoder) {
  const std::string dir = test::fresh_temp_dir("read_image", "truncated");
  write_file_atomically(dir + "/cut.png", png_header(640, 480));  // no image data after the header
  EXPECT_NE(message_of(dir + "/cut.png").find("cut.png: not a readable image"), std::string::npos);
  write_file_atomically(dir + "/text.png", "not a png");
  EXPECT_NE(message_of(dir + "/text.png").find("text.png: not a readable image"), std::string::npos);
}

}  // namespace
}  // namespace ragrasp
