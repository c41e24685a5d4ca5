#pragma once
// MobileViT-S (docs/method.md §6), module names as in ml-cvnets so that Apple's ImageNet checkpoint and the
// authors' checkpoints load by name. Returns the features at strides 8, 16 and 32 (96, 128, 160 channels).
#include <torch/torch.h>

#include "models/conv_layer.h"
#include "models/feature_taps.h"
#include "ragrasp/core/config.h"

namespace ragrasp::models {

struct BackboneFeatures {
  torch::Tensor s8, s16, s32;
};

struct MobileViTBackboneOptions {
  TORCH_ARG(double, dropout) = kAuthorsDropout;
};

class MobileViTBackboneImpl : public torch::nn::Module {
 public:
  explicit MobileViTBackboneImpl(const MobileViTBackboneOptions& options = {});
  BackboneFeatures forward(const torch::Tensor& x, FeatureTaps* taps = nullptr);

  static constexpr int64_t kChannelsS8 = 96, kChannelsS16 = 128, kChannelsS32 = 160;

 private:
  ConvLayer conv_1{nullptr};
  torch::nn::Sequential layer_1{nullptr}, layer_2{nullptr}, layer_3{nullptr}, layer_4{nullptr}, layer_5{nullptr};
};
TORCH_MODULE(MobileViTBackbone);

}  // namespace ragrasp::models
