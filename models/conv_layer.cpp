#include "models/conv_layer.h"

#include "models/fused_sequence.h"

namespace ragrasp::models {

torch::nn::Conv2d conv2d(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t groups, bool bias) {
  return torch::nn::Conv2d(
      torch::nn::Conv2dOptions(in, out, kernel).stride(stride).padding((kernel - 1) / 2).groups(groups).bias(bias));
}

ConvLayerImpl::ConvLayerImpl(const ConvLayerOptions& opts) : options(opts) {
  block = torch::nn::Sequential();
  block->push_back("conv", conv2d(opts.in(), opts.out(), opts.kernel(), opts.stride(), opts.groups()));
  if (opts.use_norm()) block->push_back("norm", batch_norm(opts.out()));
  if (opts.use_act()) block->push_back("act", torch::nn::SiLU());
  register_module("block", block);
}

torch::Tensor ConvLayerImpl::forward(const torch::Tensor& x) { return forward_fused(block, x); }

}  // namespace ragrasp::models
