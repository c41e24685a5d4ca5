#pragma once
// ConvSet (docs/method.md §6): `blocks` ResBlock(C, C/2), then, in the RAGT form, ConvBNSiLU 3x3 C->C'.
// Registered as the authors do: a Sequential `convset` of res_conv_block1..n, conv_3x3, bn, act.
#include <torch/torch.h>

#include "models/feature_taps.h"
#include "models/res_block.h"

namespace ragrasp::models {

struct ConvSetOptions {
  ConvSetOptions(int64_t in, int64_t out) : in_(in), out_(out) {}
  TORCH_ARG(int64_t, in);
  TORCH_ARG(int64_t, out);  // equal to `in` and no final conv: the RARA/RAST form
  TORCH_ARG(int64_t, blocks) = 4;
  TORCH_ARG(bool, final_conv) = true;
};

class ConvSetImpl : public torch::nn::Module {
 public:
  explicit ConvSetImpl(const ConvSetOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Sequential convset{nullptr};
};
TORCH_MODULE(ConvSet);

// Downsample conv: ConvBNSiLU 3x3 stride 2 C->hidden, ConvBNSiLU 3x3 hidden->C', registered as the
// Sequential `convdownsampling` of conv1_3x3, bn1, act1, conv2_3x3, bn2, act2.
struct DownsampleConvOptions {
  DownsampleConvOptions(int64_t in, int64_t hidden, int64_t out) : in_(in), hidden_(hidden), out_(out) {}
  TORCH_ARG(int64_t, in);
  TORCH_ARG(int64_t, hidden);
  TORCH_ARG(int64_t, out);
};

class DownsampleConvImpl : public torch::nn::Module {
 public:
  explicit DownsampleConvImpl(const DownsampleConvOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Sequential convdownsampling{nullptr};
};
TORCH_MODULE(DownsampleConv);

// Detector: `blocks` ResBlock(C, C/2), then a 1x1 conv with bias C -> 6k raw logits; the Sequential
// `detector` of res_conv_block1..n and conv2_1x1. The input of that conv is the point
// head.detector.conv_input of models/feature_taps.h.
struct DetectorOptions {
  DetectorOptions(int64_t in, int64_t outputs) : in_(in), outputs_(outputs) {}
  TORCH_ARG(int64_t, in);
  TORCH_ARG(int64_t, outputs);
  TORCH_ARG(int64_t, blocks) = 5;
};

class DetectorImpl : public torch::nn::Module {
 public:
  explicit DetectorImpl(const DetectorOptions& options);
  torch::Tensor forward(const torch::Tensor& x, FeatureTaps* taps = nullptr);

 private:
  torch::nn::Sequential detector{nullptr};
  // The Sequential's children, held again (not registered twice) to run them one by one.
  std::vector<ResBlock> blocks_;
  torch::nn::Conv2d last_conv_{nullptr};
};
TORCH_MODULE(Detector);

}  // namespace ragrasp::models
