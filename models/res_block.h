#pragma once
// ResBlock(C, M): ConvBNSiLU 3x3 C->M, ConvBN 3x3 M->C, add the input, SiLU. Registered as the authors
// do: a Sequential `res_conv_block` with children 0 (conv), 1 (bn), 2 (SiLU), 3 (conv), 4 (bn).
#include <torch/torch.h>

namespace ragrasp::models {

struct ResBlockOptions {
  ResBlockOptions(int64_t channels, int64_t hidden) : channels_(channels), hidden_(hidden) {}
  TORCH_ARG(int64_t, channels);
  TORCH_ARG(int64_t, hidden);
};

class ResBlockImpl : public torch::nn::Module {
 public:
  explicit ResBlockImpl(const ResBlockOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

  ResBlockOptions options;

 private:
  torch::nn::Sequential res_conv_block{nullptr};
};
TORCH_MODULE(ResBlock);

}  // namespace ragrasp::models
