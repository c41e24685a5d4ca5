#include "models/ragt_head.h"

namespace ragrasp::models {

RagtHeadImpl::RagtHeadImpl(const RagtHeadOptions& o) : options(o) {
  constexpr int64_t s8 = MobileViTBackboneImpl::kChannelsS8, s16 = MobileViTBackboneImpl::kChannelsS16,
                    s32 = MobileViTBackboneImpl::kChannelsS32;
  int64_t into_s32 = s16;
  if (o.s8_path()) {
    conv_downsampling1 = register_module(
        "conv_downsampling1", DownsampleConv(DownsampleConvOptions(s8, o.downsample1_hidden(), o.downsample1_out())));
    convset1 = register_module("convset1", ConvSet(ConvSetOptions(o.downsample1_out() + s16, o.convset1_out())));
    into_s32 = o.convset1_out();
  }
  conv_downsampling2 =
      register_module("conv_downsampling2",
                      DownsampleConv(DownsampleConvOptions(into_s32, o.downsample2_hidden(), o.downsample2_out())));
  convset2 = register_module("convset2", ConvSet(ConvSetOptions(o.downsample2_out() + s32, o.width())));
  transformer_encoder = register_module("transformer_encoder",
                                        GlobalTransformer(GlobalTransformerOptions(o.width(), o.ffn_dim(), o.tokens())
                                                              .layers(o.transformer_layers())
                                                              .dropout(o.dropout())));
  detector = register_module(
      "detector", Detector(DetectorOptions(o.width(), kFieldsPerAnchor * o.anchors()).blocks(o.detector_blocks())));
}

torch::Tensor RagtHeadImpl::forward(const BackboneFeatures& f, FeatureTaps* taps) {
  auto x = f.s16;
  if (options.s8_path()) {
    x = convset1->forward(torch::cat({conv_downsampling1->forward(f.s8), f.s16}, 1));
    tap(taps, "head.convset1", x);
  }
  x = convset2->forward(torch::cat({conv_downsampling2->forward(x), f.s32}, 1));
  tap(taps, "head.convset2", x);
  x = transformer_encoder->forward(x);
  tap(taps, "head.transformer_encoder", x);
  return detector->forward(x, taps);
}

}  // namespace ragrasp::models
