// The letterbox pads only as far as the resize needs: every output pixel equals the one the full square
// (the authors' pipeline: pad to a square, then resize) gives, for any aspect and both interpolations; and a
// non-square input is the letterbox of the square whose side is its long one, cut to its shape.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "datasets/letterbox.h"
#include "ragrasp/core/config.h"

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
                      got = letterbox_image(image, square_input(input), interpolation);
        ASSERT_EQ(got.size(), want.size());
        EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0)
            << size << " at " << input << ", interpolation " << interpolation;
      }
    }
  }
}

// At W x H with W >= H and the image's width deciding the scale, the scale is W / width, as on the W x W
// square: the same pixels, cut to H rows (and likewise down the columns for a tall input).
TEST(Letterbox, ANonSquareInputIsTheSquareCut) {
  std::mt19937 rng(5);
  struct Case {
    cv::Size image;
    ImageSize input;
  };
  for (const Case& c : {Case{{640, 480}, {256, 192}}, Case{{640, 480}, {224, 192}}, Case{{640, 480}, {416, 320}},
                        Case{{1280, 720}, {256, 160}}, Case{{333, 101}, {224, 160}}, Case{{480, 640}, {192, 256}},
                        Case{{480, 640}, {192, 224}}, Case{{2000, 3}, {128, 64}}}) {
    cv::Mat image(c.image, CV_8UC3);
    cv::randu(image, 0, 255);
    const int side = std::max(c.input.width, c.input.height);
    for (const int interpolation : {cv::INTER_AREA, cv::INTER_NEAREST_EXACT, cv::INTER_LINEAR}) {
      const cv::Mat square = full_square(image, side, interpolation);
      const cv::Mat want = square(cv::Rect(0, 0, c.input.width, c.input.height));
      const cv::Mat got = letterbox_image(image, c.input, interpolation);
      ASSERT_EQ(got.size(), want.size()) << c.image << " at " << c.input;
      EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0)
          << c.image << " at " << c.input << ", interpolation " << interpolation;
    }
    const Letterbox box = letterbox_for({c.image.width, c.image.height}, c.input);
    EXPECT_DOUBLE_EQ(box.scale, static_cast<double>(side) / std::max(c.image.width, c.image.height)) << c.input;
  }
  // Where the input's short side decides the scale, against the whole padded canvas (chosen to be whole pixels).
  struct CanvasCase {
    cv::Size image, canvas;
    ImageSize input;
  };
  for (const CanvasCase& c :
       {CanvasCase{{640, 480}, {960, 480}, {256, 128}}, CanvasCase{{100, 300}, {100, 400}, {64, 256}}}) {
    cv::Mat image(c.image, CV_8UC3);
    cv::randu(image, 0, 255);
    cv::Mat canvas, want;
    cv::copyMakeBorder(image, canvas, 0, c.canvas.height - image.rows, 0, c.canvas.width - image.cols,
                       cv::BORDER_CONSTANT, cv::Scalar::all(0));
    cv::resize(canvas, want, cv::Size(c.input.width, c.input.height), 0, 0, cv::INTER_AREA);
    EXPECT_EQ(cv::norm(letterbox_image(image, c.input), want, cv::NORM_INF), 0) << c.image << " at " << c.input;
  }
  // 640 x 480 at 256 x 192 fills the input: no padding.
  const cv::Mat grey(480, 640, CV_8UC3, cv::Scalar::all(128));
  const cv::Mat filled = letterbox_image(grey, {256, 192});
  EXPECT_EQ(cv::norm(filled, cv::Mat(192, 256, CV_8UC3, cv::Scalar::all(128)), cv::NORM_INF), 0);
}

TEST(Letterbox, AVeryWideImageNeedsNoSquare) {
  const cv::Mat strip(20, 20000, CV_8UC3, cv::Scalar(90, 120, 150));
  const cv::Mat out = letterbox_image(strip, square_input(64));
  EXPECT_EQ(out.size(), cv::Size(64, 64));
  EXPECT_GT(out.at<cv::Vec3b>(0, 10)[2], 0);  // the strip's first output row carries its colour (diluted)
  EXPECT_EQ(out.at<cv::Vec3b>(5, 10), cv::Vec3b(0, 0, 0));
}

}  // namespace
}  // namespace ragrasp
