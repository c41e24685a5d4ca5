#pragma once
// RARA head (docs/method.md §6, figure RARA.png): the stride-16 trunk multiplied element-wise by the region
// attention map from s32, then ResSPPF and Detector(288, 144) with 4 blocks. Output stride 16.
#include "models/conv_set.h"
#include "models/grasp_head.h"
#include "models/region_attention.h"
#include "models/res_sppf.h"
#include "ragrasp/core/config.h"

namespace ragrasp::models {

struct RaraHeadOptions {
  explicit RaraHeadOptions(int64_t anchors) : anchors_(anchors) {}
  TORCH_ARG(int64_t, anchors);
  // The widths the paper leaves open, chosen in configs/WIDTHS.md (ragrasp/core/config.h).
  TORCH_ARG(int64_t, attention_hidden) = kRaraWidths.attention_hidden;  // the TransposeConv block's 3x3 conv width
  TORCH_ARG(int64_t, sppf_pooled) = kRaraWidths.sppf_pooled;            // ResSPPF's pooled width c
  TORCH_ARG(int64_t, sppf_fuse_kernel) = kRaraWidths.sppf_fuse_kernel;  // the conv from 4c back to 288
  TORCH_ARG(int64_t, convset_blocks) = 5;
  TORCH_ARG(int64_t, detector_blocks) = 4;
};

class RaraHeadImpl : public GraspHeadImpl {
 public:
  explicit RaraHeadImpl(const RaraHeadOptions& options);
  torch::Tensor forward(const BackboneFeatures& features, FeatureTaps* taps) override;

 private:
  ConvSet convset{nullptr};
  RegionAttention region_attention{nullptr};
  ResSPPF res_sppf{nullptr};
  Detector detector{nullptr};
};

}  // namespace ragrasp::models
