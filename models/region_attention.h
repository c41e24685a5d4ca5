#pragma once
// RARA's region attention: the stride-32 feature through ResBlock(C, C/2) and the TransposeConv block
// (ConvBNSiLU 3x3, a 2x2 stride-2 transposed conv, BN, SiLU) gives a map at stride 16 that multiplies the
// trunk element-wise.
#include <torch/torch.h>

#include "models/conv_layer.h"
#include "models/res_block.h"

namespace ragrasp::models {

struct RegionAttentionOptions {
  RegionAttentionOptions(int64_t in, int64_t hidden, int64_t out) : in_(in), hidden_(hidden), out_(out) {}
  TORCH_ARG(int64_t, in);
  TORCH_ARG(int64_t, hidden);  // width of the 3x3 conv before the transposed conv
  TORCH_ARG(int64_t, out);
};

class RegionAttentionImpl : public torch::nn::Module {
 public:
  explicit RegionAttentionImpl(const RegionAttentionOptions& options);
  torch::Tensor forward(const torch::Tensor& s32);

 private:
  ResBlock res_block{nullptr};
  ConvLayer conv{nullptr};
  torch::nn::ConvTranspose2d transpose_conv{nullptr};
  SyncableBatchNorm2d bn{nullptr};
};
TORCH_MODULE(RegionAttention);

}  // namespace ragrasp::models
