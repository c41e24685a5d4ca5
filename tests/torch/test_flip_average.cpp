// Tests of test-time flip averaging: a flipped image's raw output brought back to the image's frame decodes to
// the mirrored grasps, the mappings are involutions that commute, and the average over the four views is
// flip-equivariant for any network.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "ragrasp/ram/anchor_coder.h"
#include "ragrasp/ram/flip_average.h"

namespace ragrasp {
namespace {

AnchorConfig anchors_of(int k, ImageSize input) {
  AnchorConfig c;
  c.anchors = k;
  c.stride = 32;
  c.input_size = input;
  return c;
}

torch::Tensor random_raw(int k, int grid_height, int grid_width) {
  torch::manual_seed(k);
  return torch::randn({2, 6 * k, grid_height, grid_width}) * 2;
}

// decode(unflip_raw(R)) holds, in anchor (i', j', a'), the mirror of the grasp that decode(R) holds in (i, j, a).
void expect_mirrored(int k, bool horizontal, bool vertical, ImageSize input) {
  const AnchorConfig config = anchors_of(k, input);
  const int gh = config.grid_height(), gw = config.grid_width();
  const double width = input.width, height = input.height;
  const torch::Tensor raw = random_raw(k, gh, gw);
  const torch::Tensor before = decode(raw, config);
  const torch::Tensor after = decode(unflip_raw(raw, k, horizontal, vertical), config);
  const bool mirrored = horizontal != vertical;
  for (int n = 0; n < 2; ++n)
    for (int i = 0; i < gh; ++i)
      for (int j = 0; j < gw; ++j)
        for (int a = 0; a < k; ++a) {
          const int i2 = vertical ? gh - 1 - i : i, j2 = horizontal ? gw - 1 - j : j, a2 = mirrored ? k - 1 - a : a;
          const auto b = before[n][(i * gw + j) * k + a];
          const auto m = after[n][(i2 * gw + j2) * k + a2];
          const std::string where =
              testing::PrintToString(std::vector<int>{input.width, k, horizontal, vertical, n, i, j, a});
          EXPECT_NEAR(m[0].item<double>(), b[0].item<double>(), 1e-6) << where;  // confidence
          EXPECT_NEAR(m[1].item<double>(), horizontal ? width - b[1].item<double>() : b[1].item<double>(), 1e-3)
              << where;
          EXPECT_NEAR(m[2].item<double>(), vertical ? height - b[2].item<double>() : b[2].item<double>(), 1e-3)
              << where;
          EXPECT_NEAR(m[3].item<double>(), b[3].item<double>(), 1e-3) << where;  // w
          EXPECT_NEAR(m[4].item<double>(), b[4].item<double>(), 1e-3) << where;  // h
          EXPECT_NEAR(m[5].item<double>(), mirrored ? 180.0 - b[5].item<double>() : b[5].item<double>(), 1e-3) << where;
        }
}

TEST(FlipAverage, AFlippedImagesOutputDecodesToTheMirroredGrasps) {
  for (const ImageSize input : {ImageSize{128, 128}, ImageSize{128, 96}})
    for (int k : {1, 3, 4, 9}) {
      expect_mirrored(k, true, false, input);
      expect_mirrored(k, false, true, input);
      expect_mirrored(k, true, true, input);
    }
}

TEST(FlipAverage, TheMappingsAreInvolutionsThatCommute) {
  const int k = 3;
  const torch::Tensor raw = random_raw(k, 3, 4);
  EXPECT_TRUE(unflip_raw(raw, k, false, false).equal(raw));
  for (bool h : {false, true})
    for (bool v : {false, true}) EXPECT_TRUE(unflip_raw(unflip_raw(raw, k, h, v), k, h, v).equal(raw)) << h << v;
  const torch::Tensor both = unflip_raw(raw, k, true, true);
  EXPECT_TRUE(unflip_raw(unflip_raw(raw, k, true, false), k, false, true).equal(both));
  EXPECT_TRUE(unflip_raw(unflip_raw(raw, k, false, true), k, true, false).equal(both));
  EXPECT_THROW(unflip_raw(raw, 4, true, false), c10::Error);  // 18 channels are not 4 anchors
}

// A network that knows nothing of flips (a random strided convolution): its flip average of a flipped image is
// the flipped average of the image.
TEST(FlipAverage, TheAverageOfFourViewsIsFlipEquivariant) {
  const int k = 3;
  torch::manual_seed(5);
  torch::nn::Conv2d net(torch::nn::Conv2dOptions(3, 6 * k, 32).stride(32));
  torch::NoGradGuard no_grad;
  const auto forward = [&](const torch::Tensor& x) { return net->forward(x); };
  const torch::Tensor images = torch::rand({2, 3, 128, 128});
  const torch::Tensor averaged = flip_averaged_raw(forward, images, k);
  ASSERT_EQ(averaged.sizes(), (std::vector<int64_t>{2, 6 * k, 4, 4}));
  EXPECT_FALSE(averaged.allclose(forward(images), 1e-3, 1e-3));  // the views do differ
  EXPECT_TRUE(
      flip_averaged_raw(forward, images.flip({3}), k).allclose(unflip_raw(averaged, k, true, false), 1e-5, 1e-5));
  EXPECT_TRUE(
      flip_averaged_raw(forward, images.flip({2}), k).allclose(unflip_raw(averaged, k, false, true), 1e-5, 1e-5));
  EXPECT_TRUE(
      flip_averaged_raw(forward, images.flip({2, 3}), k).allclose(unflip_raw(averaged, k, true, true), 1e-5, 1e-5));
}

}  // namespace
}  // namespace ragrasp
