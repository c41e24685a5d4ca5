#pragma once
// int8 inference on the CPU (docs/deployment.md, "int8"): post-training static quantisation of a GraspNet's
// traced graph with LibTorch's own graph-mode passes (the C++ side of Python's torch.ao.quantization
// quantize_jit), so that the result is a plain TorchScript archive: convolutions and linear layers in int8 with
// per-channel symmetric weight scales, activations uint8 with per-tensor ranges observed (min / max) on the
// calibration images (7 bits of it without VNNI: int8_activation_levels), the additions and LayerNorms quantised too.
// What stays in float is what LibTorch has no quantised kernel for, and Int8Summary names it: the attention products
// and softmax, and the SiLUs that feed them. Every other SiLU (between two quantised layers) runs as x * sigmoid(x) on
// quantised tensors, which saves the dequantise / quantise pair around it.
//
// Kernels: oneDNN (VNNI where the CPU has it) in Debian's LibTorch, FBGEMM in the official builds. oneDNN's
// quantised convolutions in LibTorch 1.13 pack their weights for one batch shape and fail on another, so the
// module runs the images of a batch one at a time: any batch size works, and a batch costs its images' time.
#include <torch/csrc/jit/api/module.h>
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

// The levels of an activation: 256 (uint8), or 128 on an x86 CPU without VNNI (AVX512-VNNI or AVX-VNNI),
// whose int8 kernels add pairs of uint8 x int8 products in 16 bits, which saturate over the full range (what
// PyTorch's reduce_range is for).
int int8_activation_levels();

// Whether this LibTorch has quantised CPU kernels; selects them (FBGEMM / x86 first, else oneDNN) when it
// does, else sets `why`.
bool select_int8_engine(std::string* why = nullptr);

// What the quantised graph holds.
struct Int8Summary {
  int convolutions = 0, linears = 0;    // run in int8
  std::map<std::string, int> in_float;  // the operators that compute in float, by kind ("aten::silu": 7)
  std::string float_list() const;       // "aten::matmul x26, aten::softmax x13, ..."
};
Int8Summary summarise_int8(const torch::jit::Module& quantised);

// `net` quantised with activation ranges observed on `calibration` (model-ready images [N, 3, S, S], S the
// config's input size; at least one image). forward(images [N, 3, S, S] float) returns the raw head output
// [N, 6k, Hg, Wg] in float, for any N. The module serialises and loads with plain torch::jit::load. `net` is
// not changed. Throws std::invalid_argument when this LibTorch has no quantised kernels or no image is given.
torch::jit::Module quantise_int8(const ModelConfig& config, models::GraspNet& net, const AnchorConfig& anchors,
                                 const std::vector<torch::Tensor>& calibration);

// For running here, not for saving: the attentions of the quantised graph fused into one operator each
// (ragrasp/deploy/fused_attention.h), and its quantize, dequantize and SiLU operators run by ragrasp's
// kernels (ragrasp/deploy/int8_kernels.h).
struct Int8InProcess {
  int attentions = 0, kernels = 0;  // how many of each were put in place
};
Int8InProcess optimise_int8_for_this_process(torch::jit::Module& quantised);

// A digest of the net's parameters and buffers and of the calibration's files (their names, sizes and last
// write times): the same net calibrated on the same images has the same key, so that a kept calibration is
// reused only for what it was made from.
std::string int8_key(models::GraspNet& net, const std::vector<std::string>& calibration_files);

}  // namespace ragrasp
