#pragma once
// The MobileViT block (docs/method.md §6): local 3x3 + 1x1 representation, 2x2 patch unfolding, L transformer
// layers over same-position tokens, folding, 1x1 projection and 3x3 fusion with the block's input.
#include <torch/torch.h>

#include "models/conv_layer.h"
#include "ragrasp/core/config.h"

namespace ragrasp::models {

struct MobileViTBlockOptions {
  MobileViTBlockOptions(int64_t channels, int64_t dim, int64_t ffn_dim, int64_t layers)
      : channels_(channels), dim_(dim), ffn_dim_(ffn_dim), layers_(layers) {}
  TORCH_ARG(int64_t, channels);
  TORCH_ARG(int64_t, dim);
  TORCH_ARG(int64_t, ffn_dim);
  TORCH_ARG(int64_t, layers);
  TORCH_ARG(int64_t, heads) = kAttentionHeads;
  TORCH_ARG(int64_t, patch) = 2;
  TORCH_ARG(double, dropout) = kAuthorsDropout;
};

class MobileViTBlockImpl : public torch::nn::Module {
 public:
  explicit MobileViTBlockImpl(const MobileViTBlockOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

  MobileViTBlockOptions options;

 private:
  torch::nn::Sequential local_rep{nullptr}, global_rep{nullptr};
  ConvLayer conv_proj{nullptr}, fusion{nullptr};
};
TORCH_MODULE(MobileViTBlock);

}  // namespace ragrasp::models
