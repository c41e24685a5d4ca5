#pragma once
// The end of a training step in one pass over each parameter: the gradient scaled by clipping's factor, AdamW's
// update (LibTorch's torch::optim::AdamW::step: decoupled weight decay, bias-corrected moments) and the weight
// average's step toward the new value. LibTorch runs these as a dozen elementwise operators a parameter, each a
// pass over memory and a dispatch; one pass reads the gradient, the parameter, both moments and the average once.
//
// The result is what clip_grad_norm_, AdamW::step and lerp_ compute one after another, to the bit: on a CPU with
// AVX2 and FMA whose LibTorch kernels are its AVX2 or AVX-512 ones, a float32 parameter laid out like its gradient
// and its state runs the one-pass kernel, which rounds where those kernels round (their multiply-adds fused);
// anything else (a GPU, another layout, LibTorch's scalar kernels) runs LibTorch's operators in AdamW's order. The
// optimiser keeps its state in torch::optim::AdamW's own records, so checkpoints and resuming are unchanged.
#include <torch/torch.h>

#include <vector>

namespace ragrasp {

// The factor clip_grad_norm_ scales the gradients by: min(1, max_norm / (|g| + 1e-6)) for the 2-norm |g| of all
// of them together, computed as LibTorch computes it (float32 on the gradients' device). 1 when no parameter has
// a gradient.
float clip_factor(const std::vector<torch::Tensor>& parameters, double max_norm);

// The weight average's side of the pass: `parameters[i]` averages the optimiser's i-th parameter (over its groups
// in order) and moves to a + weight (p - a) after p's update. The optimiser's parameters without a gradient are
// averaged too.
struct AverageStep {
  std::vector<torch::Tensor> parameters;
  float weight = 0;
};

// One AdamW step of every parameter that has a gradient, at its group's options, with the gradient times
// `gradient_scale` (the gradients themselves are left as backward wrote them), then the average's step when
// `average` is given. Throws std::invalid_argument for an average of another length or shape, or an optimiser
// with amsgrad.
void update_parameters(torch::optim::AdamW& optimizer, float gradient_scale, const AverageStep* average);

}  // namespace ragrasp
