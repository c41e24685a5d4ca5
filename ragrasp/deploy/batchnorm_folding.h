#pragma once
// BatchNorm folded into the convolution in front of it, for inference. In eval mode a BatchNorm after a
// convolution is an affine map per output channel, so the pair is one convolution with a scaled weight and
// a bias: W' = W * g / sqrt(v + eps), b' = (b - m) * g / sqrt(v + eps) + beta.
//
// The model used for checkpoints keeps the authors' state-dict names: folding works on a copy.
#include <torch/torch.h>

#include <cstdint>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"

namespace ragrasp {

struct FoldSummary {
  int folded = 0;  // BatchNorms folded into the convolution before them (and replaced by Identity)
  int kept = 0;    // BatchNorms left as they are: not directly after a Conv2d inside a Sequential
};

// Folds, in place, every BatchNorm2d that directly follows a Conv2d in a torch::nn::Sequential of `module`
// and its descendants; the convolution gains a bias, the BatchNorm becomes an Identity. The module must not
// be trained afterwards. (All of a GraspNet's BatchNorms are of this kind except the one after RARA's
// transposed convolution.)
FoldSummary fold_batchnorms(torch::nn::Module& module);

// A copy of `net` (built from `config`, the weights copied, on net's device) in eval mode, its BatchNorms
// folded. `net` is not changed.
models::GraspNet folded_copy(const ModelConfig& config, models::GraspNet& net, FoldSummary* summary = nullptr);

// For tests and benchmarks: every BatchNorm2d of `module` gets random affine weights and running statistics
// (weight in [0.5, 1.5], bias and mean in [-0.2, 0.2], variance in [0.5, 2]), drawn from torch's generator
// seeded with `seed`, so that folding is not the identity it is on fresh BatchNorms.
void randomize_batchnorms(torch::nn::Module& module, std::uint64_t seed);

}  // namespace ragrasp
