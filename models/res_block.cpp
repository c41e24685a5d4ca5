#include "models/res_block.h"

#include "models/conv_layer.h"
#include "models/fused_sequence.h"

namespace ragrasp::models {

ResBlockImpl::ResBlockImpl(const ResBlockOptions& opts) : options(opts) {
  res_conv_block =
      torch::nn::Sequential(conv2d(opts.channels(), opts.hidden(), 3), batch_norm(opts.hidden()), torch::nn::SiLU(),
                            conv2d(opts.hidden(), opts.channels(), 3), batch_norm(opts.channels()));
  register_module("res_conv_block", res_conv_block);
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  return torch::silu(forward_fused(res_conv_block, x) + x);
}

}  // namespace ragrasp::models
