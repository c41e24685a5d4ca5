#include "models/mobilevit_transformer.h"

#include "models/attention.h"

namespace ragrasp::models {

PatchAttentionImpl::PatchAttentionImpl(int64_t dim, int64_t heads) : heads_(heads) {
  TORCH_CHECK(dim % heads == 0, "attention width ", dim, " is not a multiple of ", heads, " heads");
  qkv_proj = register_module("qkv_proj", torch::nn::Linear(dim, 3 * dim));
  out_proj = register_module("out_proj", torch::nn::Linear(dim, dim));
}

torch::Tensor PatchAttentionImpl::forward(const torch::Tensor& x) {
  // ml-cvnets' MobileViT attention has no dropout on its weights.
  return out_proj->forward(fused_attention(qkv_proj->forward(x), heads_));
}

MobileViTTransformerImpl::MobileViTTransformerImpl(const MobileViTTransformerOptions& o) {
  pre_norm_mha = torch::nn::Sequential(torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.dim()})),
                                       PatchAttention(o.dim(), o.heads()), torch::nn::Dropout(o.dropout()));
  pre_norm_ffn = torch::nn::Sequential(torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.dim()})),
                                       torch::nn::Linear(o.dim(), o.ffn_dim()), torch::nn::SiLU(),
                                       torch::nn::Dropout(o.ffn_dropout()), torch::nn::Linear(o.ffn_dim(), o.dim()),
                                       torch::nn::Dropout(o.dropout()));
  register_module("pre_norm_mha", pre_norm_mha);
  register_module("pre_norm_ffn", pre_norm_ffn);
}

torch::Tensor MobileViTTransformerImpl::forward(const torch::Tensor& x) {
  auto y = x + pre_norm_mha->forward(x);
  return y + pre_norm_ffn->forward(y);
}

}  // namespace ragrasp::models
