#pragma once
// The transformer layer inside the MobileViT block, named as ml-cvnets names it:
// `pre_norm_mha` = [LayerNorm, MultiHeadAttention(qkv_proj, out_proj), Dropout] and
// `pre_norm_ffn` = [LayerNorm, Linear, SiLU, Dropout(ffn_dropout), Linear, Dropout], both residual. The
// authors' ffn_dropout is 0 (ml-cvnets' model_config.py): the module stays, so the indices match theirs.
#include <torch/torch.h>

#include "ragrasp/core/config.h"

namespace ragrasp::models {

// ml-cvnets' MultiHeadAttention: one fused qkv projection, scaled dot-product attention, output projection.
class PatchAttentionImpl : public torch::nn::Module {
 public:
  PatchAttentionImpl(int64_t dim, int64_t heads);
  // x: [B, N, dim].
  torch::Tensor forward(const torch::Tensor& x);

 private:
  int64_t heads_;
  torch::nn::Linear qkv_proj{nullptr}, out_proj{nullptr};
};
TORCH_MODULE(PatchAttention);

struct MobileViTTransformerOptions {
  MobileViTTransformerOptions(int64_t dim, int64_t ffn_dim) : dim_(dim), ffn_dim_(ffn_dim) {}
  TORCH_ARG(int64_t, dim);
  TORCH_ARG(int64_t, ffn_dim);
  TORCH_ARG(int64_t, heads) = kAttentionHeads;
  TORCH_ARG(double, dropout) = kAuthorsDropout;  // after attention and after the feed-forward block
  TORCH_ARG(double, ffn_dropout) = 0.0;          // between the feed-forward block's two linear layers
};

class MobileViTTransformerImpl : public torch::nn::Module {
 public:
  explicit MobileViTTransformerImpl(const MobileViTTransformerOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Sequential pre_norm_mha{nullptr}, pre_norm_ffn{nullptr};
};
TORCH_MODULE(MobileViTTransformer);

}  // namespace ragrasp::models
