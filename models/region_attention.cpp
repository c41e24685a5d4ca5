#include "models/region_attention.h"

namespace ragrasp::models {

RegionAttentionImpl::RegionAttentionImpl(const RegionAttentionOptions& o) {
  res_block = register_module("res_block", ResBlock(ResBlockOptions(o.in(), o.in() / 2)));
  conv = register_module("conv", ConvLayer(ConvLayerOptions(o.in(), o.hidden(), 3)));
  transpose_conv = register_module(
      "transpose_conv",
      torch::nn::ConvTranspose2d(torch::nn::ConvTranspose2dOptions(o.hidden(), o.out(), 2).stride(2).bias(false)));
  bn = register_module("bn", batch_norm(o.out()));
}

torch::Tensor RegionAttentionImpl::forward(const torch::Tensor& s32) {
  return bn->forward_silu(transpose_conv->forward(conv->forward(res_block->forward(s32))));
}

}  // namespace ragrasp::models
