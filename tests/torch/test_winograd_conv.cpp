// Winograd's F(2x2, 3x3) convolution for channels-last float32 training (models/winograd_conv.h): known values,
// agreement with torch::conv2d forward and backward on even, odd and one-pixel grids, where it applies, and that a
// block's training step through it agrees with the same step through LibTorch's convolution.
#include <ATen/autocast_mode.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <vector>

#include "models/conv_layer.h"
#include "models/winograd_conv.h"
#include "ragrasp/core/cpu_features.h"

namespace ragrasp::models {
namespace {

constexpr auto kChannelsLast = torch::MemoryFormat::ChannelsLast;
constexpr const char* kNotAvailable = "Winograd's kernels need AVX2 and FMA";

double max_relative_difference(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-12)).item<double>();
}

// Sets where Winograd's convolution applies for a scope, and back to what it was after.
struct WinogradUseFor {
  explicit WinogradUseFor(WinogradUse use) : before(set_winograd_conv3x3_use(use)) {}
  ~WinogradUseFor() { set_winograd_conv3x3_use(before); }
  WinogradUse before;
};

TEST(WinogradConv, KnownValues) {
  if (!cpu_has_avx2_fma()) GTEST_SKIP() << kNotAvailable;
  // A 3 x 3 image 1..9 and the kernel of ones: each output is the sum of its 3 x 3 neighbourhood, zeros outside.
  const auto x = torch::arange(1, 10, torch::kFloat).view({1, 1, 3, 3}).contiguous(kChannelsLast).requires_grad_();
  const auto w = torch::ones({1, 1, 3, 3}).requires_grad_();
  const auto y = winograd_conv3x3(x, w);
  EXPECT_TRUE(y.is_contiguous(kChannelsLast));
  const std::vector<float> expected = {12, 21, 16, 27, 45, 33, 24, 39, 28};
  const auto got = y.contiguous().view({-1});
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(got[i].item<float>(), expected[i], 1e-5) << i;
  // With the output gradient of ones, each input pixel's gradient counts the outputs it reaches (4 at a corner, 6 on
  // an edge, 9 in the middle), and each weight's gradient sums the input over the outputs that tap it.
  y.sum().backward();
  const std::vector<float> dx = {4, 6, 4, 6, 9, 6, 4, 6, 4};
  const std::vector<float> dw = {12, 21, 16, 27, 45, 33, 24, 39, 28};  // by symmetry, the output itself
  const auto gx = x.grad().contiguous().view({-1}), gw = w.grad().contiguous().view({-1});
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(gx[i].item<float>(), dx[i], 1e-5) << i;
    EXPECT_NEAR(gw[i].item<float>(), dw[i], 1e-5) << i;
  }
}

TEST(WinogradConv, KnownValuesOnATwoByTwoImage) {
  if (!cpu_has_avx2_fma()) GTEST_SKIP() << kNotAvailable;
  // One tile: every output sums the whole image, 10, and every input pixel reaches all four outputs.
  const auto x = torch::tensor({1.0f, 2.0f, 3.0f, 4.0f}).view({1, 1, 2, 2}).contiguous(kChannelsLast).requires_grad_();
  const auto w = torch::ones({1, 1, 3, 3}).requires_grad_();
  const auto y = winograd_conv3x3(x, w);
  y.sum().backward();
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(y.contiguous().view({-1})[i].item<float>(), 10, 1e-5) << i;
    EXPECT_NEAR(x.grad().contiguous().view({-1})[i].item<float>(), 4, 1e-5) << i;
  }
  // Weight (u, v) taps the image's rows {0}, {0, 1}, {1} for u = 0, 1, 2, and its columns alike.
  const std::vector<float> dw = {1, 3, 2, 4, 10, 6, 3, 7, 4};
  const auto gw = w.grad().contiguous().view({-1});
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(gw[i].item<float>(), dw[i], 1e-5) << i;
}

TEST(WinogradConv, AgreesWithConv2dForwardAndBackward) {
  if (!cpu_has_avx2_fma()) GTEST_SKIP() << kNotAvailable;
  torch::manual_seed(11);
  struct Shape {
    int64_t n, c, o, h, w;
  };
  // Channel counts off the vector width, odd grids (a last tile half outside), one-pixel and one-row images, and
  // the blocks' sizes at 256 x 192 px.
  for (const Shape s : {Shape{2, 5, 7, 3, 7}, Shape{1, 3, 2, 1, 1}, Shape{3, 9, 4, 1, 6}, Shape{2, 37, 19, 7, 9},
                        Shape{8, 64, 32, 24, 32}, Shape{8, 160, 320, 6, 8}}) {
    SCOPED_TRACE(c10::str(s.n, "x", s.c, "x", s.h, "x", s.w, " -> ", s.o));
    const auto x0 = (torch::randn({s.n, s.c, s.h, s.w}) + 0.5).contiguous(kChannelsLast);
    const auto w0 = torch::randn({s.o, s.c, 3, 3}) * 0.2;
    const auto dy = torch::randn({s.n, s.o, s.h, s.w}).contiguous(kChannelsLast);
    auto x = x0.clone().requires_grad_(), w = w0.clone().requires_grad_();
    auto xr = x0.clone().requires_grad_(), wr = w0.clone().requires_grad_();
    const auto y = winograd_conv3x3(x, w);
    const auto want = torch::conv2d(xr, wr, {}, 1, 1);
    y.backward(dy);
    want.backward(dy);
    EXPECT_TRUE(y.is_contiguous(kChannelsLast));
    EXPECT_TRUE(x.grad().is_contiguous(kChannelsLast));
    EXPECT_EQ(w.grad().sizes(), w.sizes());
    EXPECT_LT(max_relative_difference(y, want), 1e-5);
    EXPECT_LT(max_relative_difference(x.grad(), xr.grad()), 1e-5);
    EXPECT_LT(max_relative_difference(w.grad(), wr.grad()), 2e-5);
  }
}

TEST(WinogradConv, GradientOfTheInputOrTheWeightAlone) {
  if (!cpu_has_avx2_fma()) GTEST_SKIP() << kNotAvailable;
  torch::manual_seed(12);
  const auto x0 = torch::randn({2, 6, 5, 4}).contiguous(kChannelsLast);
  const auto w0 = torch::randn({3, 6, 3, 3});
  const auto dy = torch::randn({2, 3, 5, 4}).contiguous(kChannelsLast);
  auto x = x0.clone().requires_grad_();  // a frozen weight: the input's gradient only
  winograd_conv3x3(x, w0).backward(dy);
  auto xr = x0.clone().requires_grad_();
  torch::conv2d(xr, w0, {}, 1, 1).backward(dy);
  EXPECT_LT(max_relative_difference(x.grad(), xr.grad()), 1e-5);
  auto w = w0.clone().requires_grad_();  // the first layer: the weight's gradient only
  winograd_conv3x3(x0, w).backward(dy);
  auto wr = w0.clone().requires_grad_();
  torch::conv2d(x0, wr, {}, 1, 1).backward(dy);
  EXPECT_LT(max_relative_difference(w.grad(), wr.grad()), 2e-5);
}

TEST(WinogradConv, AppliesToStrideOnePaddingOneChannelsLastFloatTrainingOnly) {
  const auto conv_of = [](torch::nn::Conv2dOptions o) { return torch::nn::Conv2d(o.bias(false)); };
  const auto plain = conv_of(torch::nn::Conv2dOptions(8, 4, 3).padding(1));
  const auto x = torch::randn({2, 8, 6, 6}).contiguous(kChannelsLast).requires_grad_();
  // By default only where oneDNN runs its AVX2 kernels.
  EXPECT_EQ(winograd_conv3x3_applies(*plain, x), cpu_has_avx2_fma() && !onednn_runs_avx512());
  WinogradUseFor wherever(WinogradUse::kWhereverItRuns);
  if (!cpu_has_avx2_fma()) {
    EXPECT_FALSE(winograd_conv3x3_applies(*plain, x));
    GTEST_SKIP() << kNotAvailable;
  }
  EXPECT_TRUE(winograd_conv3x3_applies(*plain, x));
  EXPECT_TRUE(winograd_conv3x3_applies(*plain, x.detach()));       // the weight alone requires grad
  EXPECT_FALSE(winograd_conv3x3_applies(*plain, x.contiguous()));  // NCHW
  EXPECT_FALSE(winograd_conv3x3_applies(*plain, x.to(torch::kDouble).contiguous(kChannelsLast)));
  EXPECT_FALSE(winograd_conv3x3_applies(*plain, x.to(torch::kBFloat16).contiguous(kChannelsLast)));
  EXPECT_FALSE(winograd_conv3x3_applies(*plain, torch::randn({2, 5, 6, 6}).contiguous(kChannelsLast)));
  EXPECT_FALSE(winograd_conv3x3_applies(*conv_of(torch::nn::Conv2dOptions(8, 4, 3).padding(1).stride(2)), x));
  EXPECT_FALSE(winograd_conv3x3_applies(*conv_of(torch::nn::Conv2dOptions(8, 4, 3).padding(0)), x));
  EXPECT_FALSE(winograd_conv3x3_applies(*conv_of(torch::nn::Conv2dOptions(8, 4, 3).padding(2).dilation(2)), x));
  EXPECT_FALSE(winograd_conv3x3_applies(*conv_of(torch::nn::Conv2dOptions(8, 8, 3).padding(1).groups(8)), x));
  EXPECT_FALSE(winograd_conv3x3_applies(*conv_of(torch::nn::Conv2dOptions(8, 4, 1)), x));
  EXPECT_FALSE(winograd_conv3x3_applies(*conv_of(torch::nn::Conv2dOptions(8, 4, 3).padding(torch::kSame)), x));
  EXPECT_FALSE(winograd_conv3x3_applies(
      *conv_of(torch::nn::Conv2dOptions(8, 4, 3).padding(1).padding_mode(torch::kReflect)), x));
  EXPECT_FALSE(winograd_conv3x3_applies(*torch::nn::Conv2d(torch::nn::Conv2dOptions(8, 4, 3).padding(1)), x));  // bias
  {
    torch::NoGradGuard no_grad;  // inference runs LibTorch's convolution
    EXPECT_FALSE(winograd_conv3x3_applies(*plain, x));
  }
  {
    WinogradUseFor never(WinogradUse::kNever);
    EXPECT_FALSE(winograd_conv3x3_applies(*plain, x));
  }
  EXPECT_TRUE(winograd_conv3x3_applies(*plain, x));
  {
    at::autocast::set_cpu_enabled(true);  // bf16 autocast: LibTorch's convolution in bfloat16
    const bool applies = winograd_conv3x3_applies(*plain, x);
    at::autocast::set_cpu_enabled(false);
    EXPECT_FALSE(applies);
  }
  EXPECT_THROW(winograd_conv3x3(x.contiguous(), plain->weight), c10::Error);
  EXPECT_THROW(winograd_conv3x3(x, torch::randn({4, 8, 1, 1})), c10::Error);
}

TEST(WinogradConv, ConvLayerTrainsAsWithLibTorchsConvolution) {
  if (!cpu_has_avx2_fma()) GTEST_SKIP() << kNotAvailable;
  torch::manual_seed(13);
  ConvLayer layer(ConvLayerOptions(12, 24, 3));
  const auto x0 = torch::randn({4, 12, 10, 14}).contiguous(kChannelsLast);
  const auto step = [&](bool winograd) {
    WinogradUseFor use(winograd ? WinogradUse::kWhereverItRuns : WinogradUse::kNever);
    layer->zero_grad();
    auto x = x0.clone().requires_grad_();
    const auto y = layer->forward(x);
    y.square().sum().backward();
    std::vector<torch::Tensor> out{y.detach(), x.grad()};
    for (const auto& p : layer->parameters()) out.push_back(p.grad().clone());
    return out;
  };
  const auto with = step(true), without = step(false);
  ASSERT_EQ(with.size(), without.size());
  ASSERT_GT(with.size(), 3u);  // the output, the input's gradient, the conv's weight and the norm's parameters
  for (size_t i = 0; i < with.size(); ++i) EXPECT_LT(max_relative_difference(with[i], without[i]), 1e-4) << i;
  // Not the same computation: Winograd's sums round differently from oneDNN's.
  EXPECT_FALSE(torch::equal(with[0], without[0]));
}

}  // namespace
}  // namespace ragrasp::models
