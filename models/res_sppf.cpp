#include "models/res_sppf.h"

namespace ragrasp::models {

namespace F = torch::nn::functional;

ResSPPFImpl::ResSPPFImpl(const ResSPPFOptions& o) {
  conv = register_module("conv", ConvLayer(ConvLayerOptions(o.channels(), o.pooled(), 3)));
  if (4 * o.pooled() != o.channels())
    fuse = register_module("fuse", ConvLayer(ConvLayerOptions(4 * o.pooled(), o.channels(), o.fuse_kernel())));
  res_block1 = register_module("res_block1", ResBlock(ResBlockOptions(o.channels(), o.channels() / 2)));
  res_block2 = register_module("res_block2", ResBlock(ResBlockOptions(o.channels(), o.channels() / 2)));
}

torch::Tensor ResSPPFImpl::forward(const torch::Tensor& x) {
  auto c = conv->forward(x);
  auto p1 = F::max_pool2d(c, F::MaxPool2dFuncOptions(5).stride(1).padding(2));
  auto p2 = F::max_pool2d(p1, F::MaxPool2dFuncOptions(3).stride(1).padding(1));
  auto p3 = F::max_pool2d(p2, F::MaxPool2dFuncOptions(3).stride(1).padding(1));
  auto y = torch::cat({c, p1, p2, p3}, 1);
  if (fuse) y = fuse->forward(y);
  y = torch::silu(res_block1->forward(y) + x);
  return res_block2->forward(y);
}

}  // namespace ragrasp::models
