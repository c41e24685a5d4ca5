#include "models/rara_head.h"

#include "models/stride16_trunk.h"

namespace ragrasp::models {

RaraHeadImpl::RaraHeadImpl(const RaraHeadOptions& o) {
  convset = register_module("convset", stride16_convset(o.convset_blocks()));
  region_attention = register_module("region_attention",
                                     RegionAttention(RegionAttentionOptions(MobileViTBackboneImpl::kChannelsS32,
                                                                            o.attention_hidden(), kTrunkChannels)));
  res_sppf = register_module(
      "res_sppf", ResSPPF(ResSPPFOptions(kTrunkChannels, o.sppf_pooled()).fuse_kernel(o.sppf_fuse_kernel())));
  detector = register_module(
      "detector",
      Detector(DetectorOptions(kTrunkChannels, kFieldsPerAnchor * o.anchors()).blocks(o.detector_blocks())));
}

torch::Tensor RaraHeadImpl::forward(const BackboneFeatures& f, FeatureTaps* taps) {
  const auto trunk = convset->forward(upsample_concat(f));
  tap(taps, "head.convset", trunk);
  const auto attention = region_attention->forward(f.s32);
  tap(taps, "head.region_attention", attention);
  const auto x = res_sppf->forward(trunk * attention);
  tap(taps, "head.res_sppf", x);
  return detector->forward(x, taps);
}

}  // namespace ragrasp::models
