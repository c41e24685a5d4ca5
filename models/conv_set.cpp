#include "models/conv_set.h"

#include <string>

#include "models/conv_layer.h"
#include "models/fused_sequence.h"

namespace ragrasp::models {

namespace {

void push_res_blocks(torch::nn::Sequential& seq, int64_t channels, int64_t count) {
  for (int64_t i = 1; i <= count; ++i)
    seq->push_back("res_conv_block" + std::to_string(i), ResBlock(ResBlockOptions(channels, channels / 2)));
}

}  // namespace

ConvSetImpl::ConvSetImpl(const ConvSetOptions& o) {
  TORCH_CHECK(o.final_conv() || o.in() == o.out(), "a ConvSet without its final conv keeps its width");
  convset = torch::nn::Sequential();
  push_res_blocks(convset, o.in(), o.blocks());
  if (o.final_conv()) {
    convset->push_back("conv_3x3", conv2d(o.in(), o.out(), 3));
    convset->push_back("bn", batch_norm(o.out()));
    convset->push_back("act", torch::nn::SiLU());
  }
  register_module("convset", convset);
}

torch::Tensor ConvSetImpl::forward(const torch::Tensor& x) { return forward_fused(convset, x); }

DownsampleConvImpl::DownsampleConvImpl(const DownsampleConvOptions& o) {
  convdownsampling = torch::nn::Sequential();
  convdownsampling->push_back("conv1_3x3", conv2d(o.in(), o.hidden(), 3, 2));
  convdownsampling->push_back("bn1", batch_norm(o.hidden()));
  convdownsampling->push_back("act1", torch::nn::SiLU());
  convdownsampling->push_back("conv2_3x3", conv2d(o.hidden(), o.out(), 3));
  convdownsampling->push_back("bn2", batch_norm(o.out()));
  convdownsampling->push_back("act2", torch::nn::SiLU());
  register_module("convdownsampling", convdownsampling);
}

torch::Tensor DownsampleConvImpl::forward(const torch::Tensor& x) { return forward_fused(convdownsampling, x); }

DetectorImpl::DetectorImpl(const DetectorOptions& o) {
  detector = torch::nn::Sequential();
  push_res_blocks(detector, o.in(), o.blocks());
  for (size_t i = 0; i < detector->size(); ++i) blocks_.emplace_back(detector->ptr<ResBlockImpl>(i));
  last_conv_ = conv2d(o.in(), o.outputs(), 1, 1, 1, /*bias=*/true);
  detector->push_back("conv2_1x1", last_conv_);
  register_module("detector", detector);
}

torch::Tensor DetectorImpl::forward(const torch::Tensor& x, FeatureTaps* taps) {
  auto y = x;
  for (auto& block : blocks_) y = block->forward(y);
  tap(taps, "head.detector.conv_input", y);
  return last_conv_->forward(y);
}

}  // namespace ragrasp::models
