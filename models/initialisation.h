#pragma once
// Initial weights for training from scratch. The paper's models start their backbone from ImageNet, so
// the authors never chose an initialisation; LibTorch's layer defaults (PyTorch's) are what a plain build
// gets. `zero_residual` also zeroes the scale of the last BatchNorm of every residual branch (each
// ResBlock, and the MV2 blocks with a shortcut), as Goyal et al. ("Accurate, Large Minibatch SGD") do for
// ResNets: every such block then starts as its shortcut, and the deep head trains as a shallow one at first.
#include <torch/nn/module.h>

#include "ragrasp/core/config.h"

namespace ragrasp::models {

// Applies the scheme to a freshly built net; kPytorch leaves it as built. Returns the number of
// BatchNorm scales it zeroed.
int initialise(torch::nn::Module& net, Initialisation scheme);

}  // namespace ragrasp::models
