#pragma once
// Convolution building blocks of docs/method.md §6.
//
// Two naming schemes meet in the authors' checkpoints: the MobileViT backbone follows Apple's ml-cvnets
// (`<name>.block.conv`, `<name>.block.norm`, `<name>.block.act`), the heads name plain children
// (`conv1_3x3`, `bn1`, `res_conv_block.0`). ConvLayer is the former; the factories below serve the latter.
#include <torch/torch.h>

#include "models/batch_norm.h"

namespace ragrasp::models {

// A bias-free k x k convolution with padding (k-1)/2.
torch::nn::Conv2d conv2d(int64_t in, int64_t out, int64_t kernel, int64_t stride = 1, int64_t groups = 1,
                         bool bias = false);

struct ConvLayerOptions {
  ConvLayerOptions(int64_t in, int64_t out, int64_t kernel) : in_(in), out_(out), kernel_(kernel) {}
  TORCH_ARG(int64_t, in);
  TORCH_ARG(int64_t, out);
  TORCH_ARG(int64_t, kernel);
  TORCH_ARG(int64_t, stride) = 1;
  TORCH_ARG(int64_t, groups) = 1;
  TORCH_ARG(bool, use_norm) = true;
  TORCH_ARG(bool, use_act) = true;  // SiLU
};

// ConvBNSiLU / ConvBN / plain conv, registered as ml-cvnets does: a Sequential `block` holding
// `conv`, `norm` and `act`, run with the fused functions where they apply (forward_fused).
class ConvLayerImpl : public torch::nn::Module {
 public:
  explicit ConvLayerImpl(const ConvLayerOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

  ConvLayerOptions options;

 private:
  torch::nn::Sequential block{nullptr};
};
TORCH_MODULE(ConvLayer);

}  // namespace ragrasp::models
