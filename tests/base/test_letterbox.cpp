// The letterbox pads only as far as the resize needs: every output pixel equals the one the full square
// (the authors' pipeline: pad to a square, then resize) gives, for any aspect and both interpolations.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "datasets/letterbox.h"

namespace ragrasp {
namespace {

cv::Mat full_square(const cv::Mat& image, int input_size, int interpolation) {
  const int side = std::max(image.cols, image.rows);
  cv::Mat square;
  cv::copyMakeBorder(image, square, 0, side - image.rows, 0, side - image.cols, cv::BORDER_CONSTANT,
                     cv::Scalar::all(0));
  if (side == input_size) return square;
  cv::Mat resized;
  cv::resize(square, resized, cv::Size(input_size, input_size), 0, 0, interpolation);
  return resized;
}

TEST(Letterbox, EqualsPaddingTheWholeSquare) {
  std::mt19937 rng(3);
  for (const cv::Size size : {cv::Size(640, 480), cv::Size(480, 640), cv::Size(1280, 720), cv::Size(333, 101),
                              cv::Size(101, 333), cv::Size(416, 416), cv::Size(416, 300), cv::Size(2000, 3),
                              cv::Size(5, 1), cv::Size(1, 1), cv::Size(97, 96), cv::Size(200, 200)}) {
    cv::Mat image(size, CV_8UC3);
    cv::randu(image, 0, 255);
    for (const int input : {416, 192, 64}) {
      for (const int interpolation : {cv::INTER_AREA, cv::INTER_NEAREST_EXACT, cv::INTER_LINEAR}) {
        const cv::Mat want = full_square(image, input, interpolation),
                      got = letterbox_image(image, input, interpolation);
        ASSERT_EQ(got.size(), want.size());
        EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0)
            << size << " at " << input << ", interpolation " << interpolation;
      }
    }
  }
}

TEST(Letterbox, AVeryWideImageNeedsNoSquare) {
  const cv::Mat strip(20, 20000, CV_8UC3, cv::Scalar(90, 120, 150));
  const cv::Mat out = letterbox_image(strip, 64);
  EXPECT_EQ(out.size(), cv::Size(64, 64));
  EXPECT_GT(out.at<cv::Vec3b>(0, 10)[2], 0);  // the strip's first output row carries its colour (diluted)
  EXPECT_EQ(out.at<cv::Vec3b>(5, 10), cv::Vec3b(0, 0, 0));
}

}  // namespace
}  // namespace ragrasp
