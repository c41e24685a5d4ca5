#include "models/fused_sequence.h"

#include "models/batch_norm.h"
#include "models/winograd_conv.h"

namespace ragrasp::models {

torch::Tensor forward_fused(const torch::nn::Sequential& seq, torch::Tensor x) {
  auto& children = *seq.ptr();
  for (size_t i = 0; i < children.size(); ++i) {
    auto* norm = dynamic_cast<SyncableBatchNorm2dImpl*>(children[i].get());
    auto* conv = dynamic_cast<torch::nn::Conv2dImpl*>(children[i].get());
    if (norm && i + 1 < children.size() && dynamic_cast<torch::nn::SiLUImpl*>(children[i + 1].get()))
      x = norm->forward_silu(x), ++i;
    else if (conv && winograd_conv3x3_applies(*conv, x))
      x = winograd_conv3x3(x, conv->weight);
    else
      x = children.begin()[i].forward(x);
  }
  return x;
}

}  // namespace ragrasp::models
