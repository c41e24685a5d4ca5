// The attention of a fused projection (models/attention.h): its sliced CPU path computes what the batched
// products do, forward and backward, and the same bits at any thread count.
#include <gtest/gtest.h>

#include <cmath>

#include "models/attention.h"

namespace ragrasp {
namespace {

// softmax(q k^T / sqrt(hd)) v per head, written out with LibTorch's batched operators.
torch::Tensor reference(const torch::Tensor& qkv, int64_t heads) {
  const int64_t b = qkv.size(0), n = qkv.size(1), d = qkv.size(2) / 3, hd = d / heads;
  const auto x = qkv.reshape({b, n, 3, heads, hd}).permute({2, 0, 3, 1, 4});
  const auto w = torch::softmax(torch::matmul(x[0], x[1].transpose(-1, -2)) / std::sqrt(double(hd)), -1);
  return torch::matmul(w, x[2]).transpose(1, 2).reshape({b, n, d});
}

struct Result {
  torch::Tensor out, grad;
};

Result run(const torch::Tensor& qkv_values, const torch::Tensor& upstream, int64_t heads, bool fused) {
  torch::Tensor qkv = qkv_values.clone().requires_grad_(true);
  torch::Tensor out = fused ? models::fused_attention(qkv, heads, 0.0, true) : reference(qkv, heads);
  out.backward(upstream);
  return {out.detach(), qkv.grad()};
}

double relative(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().max().item<double>() / b.abs().max().item<double>();
}

TEST(Attention, TheSlicedPathComputesTheBatchedProductsForwardAndBackward) {
  torch::manual_seed(3);
  // 48 and 33 tokens run sliced, 12 the batched products; a head of 12 and one of 60 values.
  for (auto [batch, tokens, dim, heads] : {std::array<int64_t, 4>{6, 48, 48, 4}, {3, 33, 240, 4}, {5, 12, 48, 4}}) {
    const auto qkv = torch::randn({batch, tokens, 3 * dim});
    const auto upstream = torch::randn({batch, tokens, dim});
    const Result want = run(qkv, upstream, heads, false), got = run(qkv, upstream, heads, true);
    EXPECT_LT(relative(got.out, want.out), 1e-5) << tokens << " tokens";
    EXPECT_LT(relative(got.grad, want.grad), 1e-5) << tokens << " tokens";
    // Without gradients (evaluation) the same values.
    torch::NoGradGuard no_grad;
    EXPECT_TRUE(torch::equal(models::fused_attention(qkv, heads), got.out)) << tokens << " tokens";
  }
}

TEST(Attention, TheSlicedPathGivesTheSameBitsAtAnyThreadCount) {
  torch::manual_seed(5);
  const auto qkv = torch::randn({8, 64, 3 * 96});
  const auto upstream = torch::randn({8, 64, 96});
  const int threads = torch::get_num_threads();
  torch::set_num_threads(1);
  const Result one = run(qkv, upstream, 4, true);
  torch::set_num_threads(2);
  const Result two = run(qkv, upstream, 4, true);
  torch::set_num_threads(threads);
  EXPECT_TRUE(torch::equal(one.out, two.out));
  EXPECT_TRUE(torch::equal(one.grad, two.grad));
}

}  // namespace
}  // namespace ragrasp
