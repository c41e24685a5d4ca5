#include "models/rast_head.h"

#include <string>

#include "models/stride16_trunk.h"

namespace ragrasp::models {

RastHeadImpl::RastHeadImpl(const RastHeadOptions& o) {
  convset = register_module("convset", stride16_convset(o.convset_blocks()));
  semi_transformer = torch::nn::Sequential();
  for (int64_t i = 0; i < o.stb_blocks(); ++i)
    semi_transformer->push_back(
        SemiTransformerBlock(SemiTransformerBlockOptions(kTrunkChannels, o.ffn_dim(), o.tokens())
                                 .layers(o.transformer_layers())
                                 .dropout(o.dropout())));
  register_module("semi_transformer", semi_transformer);
  detector = register_module(
      "detector",
      Detector(DetectorOptions(kTrunkChannels, kFieldsPerAnchor * o.anchors()).blocks(o.detector_blocks())));
}

torch::Tensor RastHeadImpl::forward(const BackboneFeatures& f, FeatureTaps* taps) {
  auto x = convset->forward(upsample_concat(f));
  tap(taps, "head.convset", x);
  // Block by block (what semi_transformer->forward does) so that each block's output can be recorded.
  for (size_t i = 0; i < semi_transformer->size(); ++i) {
    x = semi_transformer->at<SemiTransformerBlockImpl>(i).forward(x);
    if (taps) taps->record("head.semi_transformer." + std::to_string(i), x);
  }
  return detector->forward(x, taps);
}

}  // namespace ragrasp::models
