#pragma once
// The Semi Transformer Block of RAST: ConvBNSiLU 3x3 stride 2, the global transformer at half resolution,
// bilinear x2 back, add the block's input, SiLU.
#include <torch/torch.h>

#include "models/conv_layer.h"
#include "models/global_transformer.h"
#include "ragrasp/core/config.h"

namespace ragrasp::models {

struct SemiTransformerBlockOptions {
  SemiTransformerBlockOptions(int64_t channels, int64_t ffn_dim, int64_t tokens)
      : channels_(channels), ffn_dim_(ffn_dim), tokens_(tokens) {}
  TORCH_ARG(int64_t, channels);
  TORCH_ARG(int64_t, ffn_dim);
  TORCH_ARG(int64_t, tokens);  // at the half-resolution grid
  TORCH_ARG(int64_t, heads) = kAttentionHeads;
  TORCH_ARG(int64_t, layers) = 4;
  TORCH_ARG(double, dropout) = kAuthorsDropout;
};

class SemiTransformerBlockImpl : public torch::nn::Module {
 public:
  explicit SemiTransformerBlockImpl(const SemiTransformerBlockOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  ConvLayer downsample{nullptr};
  GlobalTransformer transformer_encoder{nullptr};
};
TORCH_MODULE(SemiTransformerBlock);

}  // namespace ragrasp::models
