#include "models/inverted_residual.h"

#include <algorithm>

#include "models/conv_layer.h"

namespace ragrasp::models {

int64_t make_divisible(double value, int64_t divisor) {
  int64_t rounded = std::max<int64_t>(divisor, static_cast<int64_t>(value + divisor / 2.0) / divisor * divisor);
  if (rounded < 0.9 * value) rounded += divisor;
  return rounded;
}

InvertedResidualImpl::InvertedResidualImpl(const InvertedResidualOptions& opts) : options(opts) {
  const int64_t hidden = make_divisible(static_cast<double>(opts.in() * opts.expansion()));
  block = torch::nn::Sequential();
  if (opts.expansion() != 1) block->push_back("exp_1x1", ConvLayer(ConvLayerOptions(opts.in(), hidden, 1)));
  block->push_back("conv_3x3", ConvLayer(ConvLayerOptions(hidden, hidden, 3).stride(opts.stride()).groups(hidden)));
  block->push_back("red_1x1", ConvLayer(ConvLayerOptions(hidden, opts.out(), 1).use_act(false)));
  register_module("block", block);
  use_residual_ = opts.stride() == 1 && opts.in() == opts.out();
}

torch::Tensor InvertedResidualImpl::forward(const torch::Tensor& x) {
  auto y = block->forward(x);
  return use_residual_ ? x + y : y;
}

}  // namespace ragrasp::models
