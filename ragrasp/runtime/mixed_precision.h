#pragma once
// Mixed precision: which floating-point type a forward pass can compute in on a device, and the autocast
// scope that applies it. Weights, gradients and losses stay fp32; autocast runs the convolutions and matrix
// products in fp16 / bf16. On a CPU with AVX512-BF16 (AMD Zen 4, Intel Sapphire Rapids) bf16 makes a training
// step of these models markedly faster (docs/speed.md).
#include <c10/core/Device.h>
#include <c10/core/ScalarType.h>

#include <string>

#include "ragrasp/core/config.h"

namespace ragrasp {

// The tensor type of a floating-point precision: float, half or bfloat16. int8 has none (its tensors are
// quantised per layer): std::invalid_argument.
c10::ScalarType scalar_type_of(Precision precision);

// Why bf16 products would run emulated here, slower than fp32: empty when this CPU computes them in hardware
// (AVX512-BF16 or AMX-BF16) and oneDNN is not capped below them (ragrasp/core/cpu_features.h); else the reason, as a
// clause for a message.
std::string why_bf16_is_slow();
bool cpu_has_fast_bf16();  // why_bf16_is_slow() is empty

// The precision a forward pass on `device` runs in when `requested` is asked for, and why it differs.
struct PrecisionChoice {
  Precision precision;
  std::string fallback;  // empty when it is `requested`; else one sentence saying why it is not
};
// bf16 on a CPU where it would be emulated (`bf16_slow`, the reason, not empty) falls back to fp32 (emulated bf16
// runs slower than fp32); fp16 on a CPU is refused (std::invalid_argument: LibTorch has few fp16 CPU kernels), and
// so is int8 on a GPU (LibTorch's quantised kernels are the CPU's). Every other choice stands.
PrecisionChoice precision_for(Precision requested, const c10::Device& device,
                              const std::string& bf16_slow = why_bf16_is_slow());

// Autocast to `precision` on `device` for the scope's lifetime (nothing for fp32 and int8); restores the previous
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
