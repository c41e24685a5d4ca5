#pragma once
// A 3 x 3 convolution (stride 1, padding 1, one group, no bias) by Winograd's minimal filtering F(2x2, 3x3), as one
// autograd function for float32 channels-last CPU tensors in training.
//
// Why: the heads' and the MobileViT blocks' 3 x 3 convolutions run at small grids (6 x 8 to 24 x 32 at 256 x 192 px)
// where a direct convolution does 36 multiply-adds for each 2 x 2 block of outputs and input channel; Winograd's
// transform does 16, as 16 matrix products of [tiles, in] x [in, out]. Backward is the same three steps: the input
// gradient is the convolution of the output gradient with the kernel turned by 180 degrees and its channels swapped
// (in the transformed domain: the transposed matrices in reverse order), and the weight gradient is 16 products of
// the forward's transformed input with the transformed output gradient, brought back through the kernel's
// transform. The sums are ordered differently from a direct convolution's, so the results agree with
// torch::conv2d to a few float ulps of the largest output, not to the bit.
#include <torch/torch.h>

namespace ragrasp::models {

// Whether winograd_conv3x3 computes `conv` of `x`: the use set below allows it on this CPU, autograd records the call
// (grad mode on, x or the weight requiring grad, no tracer, no autocast), x is a 4-d float32 CPU tensor in
// channels-last memory, and conv is 3 x 3 with stride 1, padding 1, dilation 1, one group and no bias, its weight
// float32 on the CPU. Otherwise the caller runs conv->forward(x).
bool winograd_conv3x3_applies(const torch::nn::Conv2dImpl& conv, const torch::Tensor& x);

// Where winograd_conv3x3_applies may say yes, for every thread.
enum class WinogradUse {
  // The default: where the CPU runs the transforms' kernels (AVX2 and FMA) and oneDNN's convolutions run their AVX2
  // kernels, not their AVX-512 ones (cpu_features.h: onednn_runs_avx512), which are faster than these.
  kWhereFaster,
  kWhereverItRuns,  // wherever the CPU runs the transforms' kernels: for tests and comparisons
  kNever,
};
// Sets where it applies; returns the previous setting.
WinogradUse set_winograd_conv3x3_use(WinogradUse use);

// conv2d(x, weight, padding 1) for x [N, C, H, W] in channels-last memory and weight [O, C, 3, 3], differentiable in
// both; the output is channels-last.
torch::Tensor winograd_conv3x3(const torch::Tensor& x, const torch::Tensor& weight);

}  // namespace ragrasp::models
