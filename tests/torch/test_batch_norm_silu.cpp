// BatchNorm + SiLU fused for channels-last float32 training (models/batch_norm_silu.h): known values, agreement
// with LibTorch's two operators forward and backward (running statistics included), synchronised over ranks,
// where it applies, and that a ConvBNSiLU layer trains through it as it would through its Sequential.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "models/batch_norm.h"
#include "models/batch_norm_silu.h"
#include "models/conv_layer.h"

namespace ragrasp::models {
namespace {

constexpr auto kChannelsLast = torch::MemoryFormat::ChannelsLast;
constexpr const char* kNotAvailable = "no fused kernels in this build or on this CPU (x86-64 GCC build, AVX2 and FMA)";

double silu(double z) { return z / (1 + std::exp(-z)); }

double max_relative_difference(const torch::Tensor& a, const torch::Tensor& b) {
  return ((a - b).abs().max() / b.abs().max().clamp_min(1e-12)).item<double>();
}

TEST(BatchNormSiLU, KnownValues) {
  const auto x = torch::tensor({-1.0f, 1.0f, 3.0f, 5.0f, 0.0f, 2.0f}).view({1, 3, 2, 1}).contiguous(kChannelsLast);
  if (!batch_norm_silu_available()) GTEST_SKIP() << kNotAvailable;
  // Each channel holds two values one apart from their mean (0, 4 and 1): biased variance 1, unbiased 2. Weight
  // 2 and bias 0.5 on channel 0, weight 1 and bias 0 on channel 1, weight 100 on channel 2, far into SiLU's tails
  // (exp(-100) is past the polynomial's clamp).
  const auto weight = torch::tensor({2.0f, 1.0f, 100.0f});
  const auto bias = torch::tensor({0.5f, 0.0f, 0.0f});
  auto running_mean = torch::zeros({3});
  auto running_var = torch::ones({3});
  const auto y = batch_norm_silu_training(x, weight, bias, running_mean, running_var, 0.1, 1e-5);
  EXPECT_TRUE(y.is_contiguous(kChannelsLast));
  const double h = 1 / std::sqrt(1 + 1e-5);  // |x - mean| / sqrt(var + eps)
  const std::vector<double> expected = {silu(-2 * h + 0.5), silu(2 * h + 0.5), silu(-h), silu(h), 0.0, 100 * h};
  const auto got = y.contiguous().view({-1});  // NCHW order: channel 0's two values, then channel 1's, ...
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(got[i].item<double>(), expected[i], 1e-6 * (1 + expected[i])) << i;
  const std::vector<double> mean = {0.0, 0.4, 0.1};  // 0.9 * 0 + 0.1 * the batch's mean
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(running_mean[c].item<double>(), mean[c], 1e-6) << c;
    EXPECT_NEAR(running_var[c].item<double>(), 1.1, 1e-6) << c;  // 0.9 * 1 + 0.1 * 2
  }
}

struct Grads {
  torch::Tensor y, dx, dweight, dbias, running_mean, running_var;
};

Grads run(const torch::Tensor& x0, const torch::Tensor& w0, const torch::Tensor& b0, const torch::Tensor& dy,
          bool fused, BatchNormSync* sync = nullptr) {
  auto x = x0.clone().requires_grad_(true);
  auto w = w0.clone().requires_grad_(true);
  auto b = b0.clone().requires_grad_(true);
  Grads g;
  g.running_mean = torch::full({x0.size(1)}, 0.25);
  g.running_var = torch::full({x0.size(1)}, 2.0);
  g.y = fused ? batch_norm_silu_training(x, w, b, g.running_mean, g.running_var, 0.1, 1e-5, sync)
              : torch::silu(torch::batch_norm(x, w, b, g.running_mean, g.running_var, true, 0.1, 1e-5, false));
  g.y.backward(dy);
  g.dx = x.grad();
  g.dweight = w.grad();
  g.dbias = b.grad();
  return g;
}

TEST(BatchNormSiLU, AgreesWithBatchNormThenSiLUForwardAndBackward) {
  torch::manual_seed(3);
  // Channel counts off the vector width, a few rows and many (with two rows the input gradient is zero, the
  // normalised values being +-1 whatever the input); values off zero mean so that the variance's subtraction
  // matters; large weights for large normalised values.
  for (const std::vector<int64_t> shape :
       {std::vector<int64_t>{2, 5, 3, 7}, {8, 64, 24, 32}, {4, 640, 3, 4}, {1, 3, 1, 3}, {3, 37, 11, 13}}) {
    const auto x = (torch::randn(shape) * 3 + 2).contiguous(kChannelsLast);
    if (!batch_norm_silu_available()) GTEST_SKIP() << kNotAvailable;
    const auto w = torch::rand({shape[1]}) * 40 - 20;  // |w| up to 20: normalised values up to about +-100
    const auto b = torch::randn({shape[1]});
    const auto dy = torch::randn(shape).contiguous(kChannelsLast);
    const auto want = run(x, w, b, dy, false);
    const auto got = run(x, w, b, dy, true);
    SCOPED_TRACE(c10::str(shape));
    EXPECT_TRUE(got.dx.is_contiguous(kChannelsLast));
    EXPECT_LT(max_relative_difference(got.y, want.y), 2e-5);
    EXPECT_LT(max_relative_difference(got.dx, want.dx), 2e-4);
    EXPECT_LT(max_relative_difference(got.dweight, want.dweight), 1e-4);
    EXPECT_LT(max_relative_difference(got.dbias, want.dbias), 1e-4);
    EXPECT_LT(max_relative_difference(got.running_mean, want.running_mean), 1e-5);
    EXPECT_LT(max_relative_difference(got.running_var, want.running_var), 1e-5);
  }
}

// Stands for a second rank whose batch is this one's: every sum over the ranks is twice this rank's.
class TwinRank : public BatchNormSync {
 public:
  torch::Tensor all_reduce_sum(const torch::Tensor& t) override {
    ++sums;
    return t * 2;
  }
  int sums = 0;
};

TEST(BatchNormSiLU, SynchronisedItNormalisesWithEveryRanksBatch) {
  torch::manual_seed(5);
  const std::vector<int64_t> shape{2, 37, 5, 6};
  const auto x = (torch::randn(shape) * 3 + 2).contiguous(kChannelsLast);
  if (!batch_norm_silu_available()) GTEST_SKIP() << kNotAvailable;
  const auto w = torch::rand({shape[1]}) * 4 - 2;
  const auto b = torch::randn({shape[1]});
  const auto dy = torch::randn(shape).contiguous(kChannelsLast);
  TwinRank twin;
  const auto got = run(x, w, b, dy, true, &twin);
  EXPECT_EQ(twin.sums, 2);  // one forward, one backward
  // Both ranks' batch has this batch's mean and variance: the output and the input gradient are those of the
  // batch alone, and the weight's and bias's gradients are this rank's sums.
  const auto alone = run(x, w, b, dy, false);
  EXPECT_LT(max_relative_difference(got.y, alone.y), 2e-5);
  EXPECT_LT(max_relative_difference(got.dx, alone.dx), 2e-4);
  EXPECT_LT(max_relative_difference(got.dweight, alone.dweight), 1e-4);
  EXPECT_LT(max_relative_difference(got.dbias, alone.dbias), 1e-4);
  // The running variance is the unbiased one of both batches together: over 2n rows, not n.
  const auto both = run(torch::cat({x, x}).contiguous(kChannelsLast), w, b, torch::cat({dy, dy}), false);
  EXPECT_LT(max_relative_difference(got.running_mean, both.running_mean), 1e-5);
  EXPECT_LT(max_relative_difference(got.running_var, both.running_var), 1e-5);
  EXPECT_GT(max_relative_difference(alone.running_var, both.running_var), 1e-3);
}

TEST(BatchNormSiLU, AppliesToChannelsLastFloatTrainingActivationsOnly) {
  const auto x = torch::randn({2, 8, 4, 4});
  if (!batch_norm_silu_available()) {
    EXPECT_FALSE(batch_norm_silu_applies(x.contiguous(kChannelsLast)));
    GTEST_SKIP() << kNotAvailable;
  }
  EXPECT_TRUE(batch_norm_silu_applies(x.contiguous(kChannelsLast)));
  EXPECT_FALSE(batch_norm_silu_applies(x));  // NCHW
  EXPECT_FALSE(batch_norm_silu_applies(x.to(torch::kBFloat16).contiguous(kChannelsLast)));
  EXPECT_FALSE(batch_norm_silu_applies(x.to(torch::kDouble).contiguous(kChannelsLast)));
  EXPECT_FALSE(batch_norm_silu_applies(torch::randn({1, 8, 1, 1})));  // one value per channel
  EXPECT_FALSE(batch_norm_silu_applies(torch::randn({8, 4, 4})));
  auto running = torch::zeros({8});
  EXPECT_THROW(batch_norm_silu_training(x, torch::ones({8}), torch::zeros({8}), running, running, 0.1, 1e-5),
               c10::Error);
}

TEST(BatchNormSiLU, ConvBNSiLULayerTrainsAsItsSequentialDoes) {
  if (!batch_norm_silu_available()) GTEST_SKIP() << "the fused kernel needs AVX2 and FMA";
  torch::manual_seed(5);
  ConvLayer layer(ConvLayerOptions(6, 16, 3).stride(2));
  ConvLayer reference(ConvLayerOptions(6, 16, 3).stride(2));
  {
    torch::NoGradGuard no_grad;
    auto from = layer->named_parameters();
    for (auto& p : reference->named_parameters()) p.value().copy_(from[p.key()]);
  }
  const auto x = torch::randn({4, 6, 20, 24}).contiguous(kChannelsLast);
  const auto y = layer->forward(x);
  // The reference runs its children one after another: conv, LibTorch's batch_norm, SiLU.
  const auto children = reference->named_modules("", /*include_self=*/false);
  auto conv = children["block.conv"]->as<torch::nn::Conv2d>();
  auto norm = children["block.norm"]->as<SyncableBatchNorm2d>();
  const auto want = torch::silu(norm->forward(conv->forward(x)));
  // The layer ran the fused kernel, which rounds otherwise than LibTorch's two operators, and agrees with them.
  EXPECT_TRUE(batch_norm_silu_applies(conv->forward(x)));
  EXPECT_FALSE(torch::equal(y, want));
  EXPECT_LT(max_relative_difference(y, want), 2e-5);
  y.square().sum().backward();
  want.square().sum().backward();
  auto grads = reference->named_parameters();
  for (const auto& p : layer->named_parameters())
    EXPECT_LT(max_relative_difference(p.value().grad(), grads[p.key()].grad()), 2e-4) << p.key();
  auto buffers = reference->named_buffers();
  for (const auto& b : layer->named_buffers())
    EXPECT_TRUE(torch::allclose(b.value().to(torch::kDouble), buffers[b.key()].to(torch::kDouble), 1e-5, 1e-6))
        << b.key();
}

}  // namespace
}  // namespace ragrasp::models
