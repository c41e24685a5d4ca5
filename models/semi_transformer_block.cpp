#include "models/semi_transformer_block.h"

namespace ragrasp::models {

namespace F = torch::nn::functional;

SemiTransformerBlockImpl::SemiTransformerBlockImpl(const SemiTransformerBlockOptions& o) {
  downsample = register_module("downsample", ConvLayer(ConvLayerOptions(o.channels(), o.channels(), 3).stride(2)));
  transformer_encoder = register_module(
      "transformer_encoder", GlobalTransformer(GlobalTransformerOptions(o.channels(), o.ffn_dim(), o.tokens())
                                                   .heads(o.heads())
                                                   .layers(o.layers())
                                                   .dropout(o.dropout())));
}

torch::Tensor SemiTransformerBlockImpl::forward(const torch::Tensor& x) {
  auto y = transformer_encoder->forward(downsample->forward(x));
  y = F::interpolate(y, F::InterpolateFuncOptions()
                            .size(std::vector<int64_t>{x.size(2), x.size(3)})
                            .mode(torch::kBilinear)
                            .align_corners(false));
  return torch::silu(y + x);
}

}  // namespace ragrasp::models
