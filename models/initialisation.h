#pragma once
// Initial weights of a fresh build.
// - `pytorch`: LibTorch's layer defaults, what a plain build gets.
// - `authors`: the authors' `init_parameters`, applied to every module (the transformers included): Conv2d
//   kaiming-normal (fan_out, gain sqrt 2), bias 0; BatchNorm and LayerNorm weight 1, bias 0; Linear
//   truncated normal (mean 0, std 0.02, cut at ±2), bias 0. Only what is one of those layers is touched: the
//   global transformer's fused input projection (a bare parameter, as in PyTorch's MultiheadAttention)
//   keeps its xavier-uniform start, RARA's transposed conv its default, as in the authors' code.
// - `zero_residual`: LibTorch's defaults, then the scale of the last BatchNorm of every residual branch (each
//   ResBlock, and the MV2 blocks with a shortcut) zeroed, as Goyal et al. ("Accurate, Large Minibatch SGD") do
//   for ResNets: every such block then starts as its shortcut, and the deep head trains as a shallow one at
//   first.
#include <torch/nn/module.h>

#include "ragrasp/core/config.h"

namespace ragrasp::models {

// PyTorch's trunc_normal_: N(mean, std) restricted to [low, high] (absolute bounds), by inverse CDF.
void truncated_normal_(torch::Tensor& t, double mean, double std, double low, double high);

// Applies the scheme to a freshly built net; kPytorch leaves it as built. Returns the number of tensors it
// set (kAuthors) or of BatchNorm scales it zeroed (kZeroResidual).
int initialise(torch::nn::Module& net, Initialisation scheme);

}  // namespace ragrasp::models
