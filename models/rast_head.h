#pragma once
// RAST head (docs/method.md §6, figure RAST.png): the stride-16 trunk, two Semi Transformer Blocks,
// Detector(288, 144) with 5 blocks. Output stride 16.
#include "models/conv_set.h"
#include "models/grasp_head.h"
#include "models/semi_transformer_block.h"
#include "ragrasp/core/config.h"

namespace ragrasp::models {

struct RastHeadOptions {
  RastHeadOptions(int64_t anchors, int64_t tokens) : anchors_(anchors), tokens_(tokens) {}
  TORCH_ARG(int64_t, anchors);
  TORCH_ARG(int64_t, tokens);                 // cells of the STB's half-resolution (stride-32) grid
  TORCH_ARG(int64_t, ffn_dim) = kRastFfnDim;  // ragrasp/core/config.h
  TORCH_ARG(int64_t, stb_blocks) = 2;
  TORCH_ARG(int64_t, transformer_layers) = 4;
  TORCH_ARG(int64_t, convset_blocks) = 5;
  TORCH_ARG(int64_t, detector_blocks) = 5;
  TORCH_ARG(double, dropout) = kAuthorsDropout;
};

class RastHeadImpl : public GraspHeadImpl {
 public:
  explicit RastHeadImpl(const RastHeadOptions& options);
  torch::Tensor forward(const BackboneFeatures& features, FeatureTaps* taps) override;

 private:
  ConvSet convset{nullptr};
  torch::nn::Sequential semi_transformer{nullptr};
  Detector detector{nullptr};
};

}  // namespace ragrasp::models
