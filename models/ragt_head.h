#pragma once
// RAGT heads (docs/method.md §6, figure RAGT.png). RAGT-3: s8 -> downsample conv -> concat s16 -> ConvSet ->
// downsample conv -> concat s32 -> ConvSet -> global transformer -> Detector, at stride 32. RAGT-2 drops
// the s8 path and starts from s16. Concats put the downsampled path first, the backbone feature second.
#include "models/conv_set.h"
#include "models/global_transformer.h"
#include "models/grasp_head.h"
#include "ragrasp/core/config.h"

namespace ragrasp::models {

struct RagtHeadOptions {
  RagtHeadOptions(int64_t anchors, int64_t tokens) : anchors_(anchors), tokens_(tokens) {}
  TORCH_ARG(int64_t, anchors);
  TORCH_ARG(int64_t, tokens);       // grid cells at the configured input size
  TORCH_ARG(bool, s8_path) = true;  // RAGT-3 when true, RAGT-2 when false
  // The widths default to RAGT-3's (ragrasp/core/config.h).
  TORCH_ARG(int64_t, downsample1_hidden) = kRagt3Widths.downsample1_hidden;
  TORCH_ARG(int64_t, downsample1_out) = kRagt3Widths.downsample1_out;
  TORCH_ARG(int64_t, convset1_out) = kRagt3Widths.convset1_out;
  TORCH_ARG(int64_t, downsample2_hidden) = kRagt3Widths.downsample2_hidden;
  TORCH_ARG(int64_t, downsample2_out) = kRagt3Widths.downsample2_out;
  TORCH_ARG(int64_t, width) = kRagt3Widths.width;  // ConvSet 2 output = transformer and Detector width
  TORCH_ARG(int64_t, ffn_dim) = kRagt3Widths.ffn_dim;
  TORCH_ARG(int64_t, transformer_layers) = 4;
  TORCH_ARG(int64_t, detector_blocks) = 5;
  TORCH_ARG(double, dropout) = kAuthorsDropout;
};

class RagtHeadImpl : public GraspHeadImpl {
 public:
  explicit RagtHeadImpl(const RagtHeadOptions& options);
  torch::Tensor forward(const BackboneFeatures& features, FeatureTaps* taps) override;

  RagtHeadOptions options;

 private:
  DownsampleConv conv_downsampling1{nullptr}, conv_downsampling2{nullptr};
  ConvSet convset1{nullptr}, convset2{nullptr};
  GlobalTransformer transformer_encoder{nullptr};
  Detector detector{nullptr};
};

}  // namespace ragrasp::models
