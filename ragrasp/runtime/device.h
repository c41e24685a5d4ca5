#pragma once
// Where and on how many threads torch runs: one spelling of --device for every verb, one rule for the
// thread count, and the layout convolutions run fastest in.
#include <torch/nn/module.h>
#include <torch/types.h>

#include <string>

namespace ragrasp {

// CUDA when LibTorch has it and a GPU is present, else the CPU.
torch::Device default_device();
// "auto" (default_device), "cpu", "cuda", "cuda:N". Throws std::invalid_argument naming what is allowed, and
// on a CUDA device where this LibTorch has no CUDA or no GPU is present.
torch::Device parse_device(const std::string& name);
inline constexpr const char* kDeviceHelp = "auto (the GPU when there is one), cpu, cuda, cuda:N";

// The machine's hardware threads (at least 1).
int hardware_threads();
// The most intra-op threads a command may ask for: 4 per hardware thread (more only oversubscribe the cores).
int max_torch_threads();
// Sets torch's intra-op threads: `threads` when positive, else one per hardware thread (LibTorch's own
// default can be lower). Throws std::invalid_argument for a negative count or one above max_torch_threads().
// Returns the count in force.
int configure_torch_threads(int threads = 0);
// LibTorch's own intra-op thread count, as it was before configure_torch_threads first changed it (what a
// program that sets none runs with).
int libtorch_default_threads();

// Puts the module's 4-D parameters (convolution weights) in channels-last layout, in place (the same tensors, so an
// optimiser holding them keeps them). oneDNN's and cuDNN's convolutions then run in NHWC without reordering
// their inputs and outputs at every layer, and their outputs stay channels-last.
void to_channels_last(torch::nn::Module& module);

}  // namespace ragrasp
