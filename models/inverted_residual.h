#pragma once
// MV2 inverted residual (ml-cvnets `InvertedResidual`): 1x1 expansion (omitted when e = 1), depthwise 3x3
// with the stride, 1x1 projection without activation; a residual when stride 1 and C = C'.
#include <torch/torch.h>

namespace ragrasp::models {

struct InvertedResidualOptions {
  InvertedResidualOptions(int64_t in, int64_t out) : in_(in), out_(out) {}
  TORCH_ARG(int64_t, in);
  TORCH_ARG(int64_t, out);
  TORCH_ARG(int64_t, stride) = 1;
  TORCH_ARG(int64_t, expansion) = 4;
};

class InvertedResidualImpl : public torch::nn::Module {
 public:
  explicit InvertedResidualImpl(const InvertedResidualOptions& options);
  torch::Tensor forward(const torch::Tensor& x);
  bool has_residual() const { return use_residual_; }

  InvertedResidualOptions options;

 private:
  torch::nn::Sequential block{nullptr};
  bool use_residual_ = false;
};
TORCH_MODULE(InvertedResidual);

// ml-cvnets' make_divisible: rounds to the nearest multiple of 8, never more than 10 % below.
int64_t make_divisible(double value, int64_t divisor = 8);

}  // namespace ragrasp::models
