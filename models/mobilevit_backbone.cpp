#include "models/mobilevit_backbone.h"

#include "models/inverted_residual.h"
#include "models/mobilevit_block.h"

namespace ragrasp::models {

namespace {

torch::nn::Sequential vit_stage(int64_t in, int64_t out, int64_t dim, int64_t ffn, int64_t layers, double dropout) {
  return torch::nn::Sequential(InvertedResidual(InvertedResidualOptions(in, out).stride(2)),
                               MobileViTBlock(MobileViTBlockOptions(out, dim, ffn, layers).dropout(dropout)));
}

}  // namespace

MobileViTBackboneImpl::MobileViTBackboneImpl(const MobileViTBackboneOptions& o) {
  conv_1 = register_module("conv_1", ConvLayer(ConvLayerOptions(3, 16, 3).stride(2)));
  layer_1 = register_module("layer_1", torch::nn::Sequential(InvertedResidual(InvertedResidualOptions(16, 32))));
  layer_2 =
      register_module("layer_2", torch::nn::Sequential(InvertedResidual(InvertedResidualOptions(32, 64).stride(2)),
                                                       InvertedResidual(InvertedResidualOptions(64, 64)),
                                                       InvertedResidual(InvertedResidualOptions(64, 64))));
  layer_3 = register_module("layer_3", vit_stage(64, kChannelsS8, 144, 288, 2, o.dropout()));
  layer_4 = register_module("layer_4", vit_stage(kChannelsS8, kChannelsS16, 192, 384, 4, o.dropout()));
  layer_5 = register_module("layer_5", vit_stage(kChannelsS16, kChannelsS32, 240, 480, 3, o.dropout()));
}

BackboneFeatures MobileViTBackboneImpl::forward(const torch::Tensor& x, FeatureTaps* taps) {
  BackboneFeatures f;
  auto y = conv_1->forward(x);
  tap(taps, "backbone.conv_1", y);
  y = layer_1->forward(y);
  tap(taps, "backbone.layer_1", y);
  y = layer_2->forward(y);
  tap(taps, "backbone.layer_2", y);
  f.s8 = layer_3->forward(y);
  tap(taps, "backbone.layer_3", f.s8);
  f.s16 = layer_4->forward(f.s8);
  tap(taps, "backbone.layer_4", f.s16);
  f.s32 = layer_5->forward(f.s16);
  tap(taps, "backbone.layer_5", f.s32);
  return f;
}

}  // namespace ragrasp::models
