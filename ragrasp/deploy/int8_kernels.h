#pragma once
// Faster kernels for the int8 graph's glue (ragrasp/deploy/int8_quantization.h), registered under
// ragrasp_inference like the fused attention, and put in place at run time only: a saved archive keeps plain
// ATen operators.
//
// Debian's LibTorch is built without FBGEMM, and its quantize_per_tensor and dequantize then convert one
// element at a time on one thread; here they are parallel loops the compiler vectorises, with the same
// rounding (nearest, ties to even, as std::nearbyint). A SiLU between quantised layers is
// quantized::mul(q, sigmoid(q)): a function of q's 256 levels, so it becomes a lookup in the table of those
// ATen operators applied to the 256 levels themselves, which gives each element what they give it.
#include <torch/csrc/jit/ir/ir.h>
#include <torch/torch.h>

namespace ragrasp {

// quantize_per_tensor(x, scale, zero_point, quint8) for a float CPU tensor (any other input: ATen's).
torch::Tensor quantize_to_uint8(const torch::Tensor& x, double scale, int64_t zero_point, c10::ScalarType dtype);
// q.dequantize() for a per-tensor quint8 CPU tensor (any other input: ATen's).
torch::Tensor dequantize_uint8(const torch::Tensor& q);
// quantized::mul(q, sigmoid(q), scale, zero_point) for a per-tensor quint8 CPU tensor, by table.
torch::Tensor quantized_silu(const torch::Tensor& q, double scale, int64_t zero_point);

// Puts the three in place of their ATen forms in `graph`. Returns how many operators it replaced.
int use_int8_kernels(const std::shared_ptr<torch::jit::Graph>& graph);

}  // namespace ragrasp
