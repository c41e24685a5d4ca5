#pragma once
// BatchNorm in training mode followed by SiLU, as one autograd function for float32 channels-last CPU tensors:
// silu(batch_norm(x, weight, bias, training = true)), its running statistics updated as torch::batch_norm
// updates them (the batch's mean and unbiased variance, blended with `momentum`).
//
// Why: in a training step BatchNorm and SiLU apart make about thirteen passes over each activation forward and
// backward (statistics, normalise, activate; SiLU's backward; BatchNorm's reductions and input gradient) and keep
// two copies of it for backward (the input and the normalised values). Here forward reads the input twice
// (statistics, then normalise-and-activate) and backward makes two passes (SiLU's gradient and BatchNorm's
// reductions, then the input gradient in place), recomputing the normalised value from the saved input, the only
// copy kept. The arithmetic is BatchNorm's and SiLU's, rounded differently (sums in float blocks added in double,
// a polynomial exp), so it agrees with the unfused operators to a few float ulps, not to the bit.
#include <torch/torch.h>

namespace ragrasp::models {

class BatchNormSync;  // models/batch_norm.h

// Whether this build and CPU have the fused function's kernels: built by GCC (or a compiler like it) for x86-64,
// running on a CPU with AVX2 and FMA.
bool batch_norm_silu_available();

// Whether batch_norm_silu_training takes `x`: the kernels are available, and `x` is a 4-d float32 CPU tensor,
// channels-last contiguous, with more than one value per channel. Otherwise the caller runs BatchNorm and SiLU
// apart.
bool batch_norm_silu_applies(const torch::Tensor& x);

// silu(batch_norm(x, weight, bias, running_mean, running_var, training = true, momentum, eps)), differentiable in
// x, weight and bias; running_mean and running_var are updated in place. The output is channels-last. With a
// `sync`, the statistics are those of every rank's batch (two sums over the ranks forward, two backward), as
// SyncableBatchNorm2d's synchronised forward computes them; the weight's and bias's gradients stay this rank's.
torch::Tensor batch_norm_silu_training(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                       const torch::Tensor& running_mean, const torch::Tensor& running_var,
                                       double momentum, double eps, BatchNormSync* sync = nullptr);

}  // namespace ragrasp::models
