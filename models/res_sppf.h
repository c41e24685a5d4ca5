#pragma once
// ResSPPF of RARA: ConvBNSiLU 3x3 C->c, max-pools 5/1/2, 3/1/1, 3/1/1 chained, concat the conv output and
// the three pools (4c channels), a ConvBNSiLU (fuse_kernel) back to C where 4c != C, ResBlock(C, C/2), add
// the input, SiLU, ResBlock(C, C/2). The widths around the concat are not published: see configs/WIDTHS.md.
#include <torch/torch.h>

#include "models/conv_layer.h"
#include "models/res_block.h"

namespace ragrasp::models {

struct ResSPPFOptions {
  ResSPPFOptions(int64_t channels, int64_t pooled) : channels_(channels), pooled_(pooled) {}
  TORCH_ARG(int64_t, channels);
  TORCH_ARG(int64_t, pooled);  // c: the width of the conv whose output is pooled
  TORCH_ARG(int64_t, fuse_kernel) = 3;
};

class ResSPPFImpl : public torch::nn::Module {
 public:
  explicit ResSPPFImpl(const ResSPPFOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  ConvLayer conv{nullptr}, fuse{nullptr};
  ResBlock res_block1{nullptr}, res_block2{nullptr};
};
TORCH_MODULE(ResSPPF);

}  // namespace ragrasp::models
