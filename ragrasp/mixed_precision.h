#pragma once
// Mixed precision: the floating-point type a forward pass computes in, and the autocast scope that
// applies it. Weights, gradients and losses stay fp32; autocast runs the convolutions and matrix
// products in fp16 / bf16. On a CPU with AVX512-BF16 (AMD Zen 4, Intel Sapphire Rapids), bf16 roughly
// halves a training step of these models.
#include <c10/core/Device.h>

#include <string>

namespace ragrasp {

enum class Precision { kFloat32, kFloat16, kBFloat16 };

// "fp32", "fp16", "bf16"; parse_precision throws std::invalid_argument naming what is allowed.
const char* precision_name(Precision precision);
Precision parse_precision(const std::string& name);

// Whether this CPU computes bf16 products in hardware (AVX512-BF16 or AMX-BF16). Without them oneDNN's bf16
// kernels emulate the type and run slower than fp32.
bool cpu_has_fast_bf16();

// Autocast to `precision` on `device` for the scope's lifetime (nothing for fp32); restores the previous
// state. CPU autocast in LibTorch 1.13 passes bf16 input with fp32 weights to layer_norm, whose kernel
// cannot mix them, and its bf16 SiLU is slow: while this library is linked, both run in fp32 under CPU
// autocast (the next convolution or linear layer casts their output down again).
class AutocastScope {
 public:
  AutocastScope(Precision precision, const c10::Device& device);
  ~AutocastScope();
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool active_, cuda_;
  bool was_enabled_ = false;
  c10::ScalarType was_dtype_ = c10::ScalarType::Float;
};

}  // namespace ragrasp
