#pragma once
// The convolution, BatchNorm and SiLU sequences of the blocks, run with the fused functions where they apply.
#include <torch/torch.h>

namespace ragrasp::models {

// seq->forward(x), except that each BatchNorm followed by a SiLU runs as one (SyncableBatchNorm2dImpl::forward_silu)
// and each 3 x 3 convolution that winograd_conv3x3 takes runs as Winograd's (models/winograd_conv.h).
torch::Tensor forward_fused(const torch::nn::Sequential& seq, torch::Tensor x);

}  // namespace ragrasp::models
