#include "ragrasp/runtime/mixed_precision.h"

#include <ATen/ATen.h>
#include <ATen/autocast_mode.h>
#include <fmt/format.h>
#include <torch/library.h>

#include <stdexcept>

#include "ragrasp/core/cpu_features.h"

namespace ragrasp {

namespace {

c10::optional<at::Tensor> as_float(const c10::optional<at::Tensor>& t) {
  return t && t->defined() ? c10::optional<at::Tensor>(t->to(at::kFloat)) : t;
}

// layer_norm under CPU autocast: in fp32, as CUDA autocast runs it (its output goes on in fp32, and the next
// linear layer casts it down again).
at::Tensor layer_norm_in_float(const at::Tensor& input, c10::IntArrayRef shape, const c10::optional<at::Tensor>& weight,
                               const c10::optional<at::Tensor>& bias, double eps, bool cudnn_enable) {
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  return at::layer_norm(input.to(at::kFloat), shape, as_float(weight), as_float(bias), eps, cudnn_enable);
}

// SiLU under CPU autocast: in fp32. LibTorch 1.13's bf16 SiLU kernels are scalar and several times slower
// than the vectorised fp32 ones, forward and backward.
at::Tensor silu_in_float(const at::Tensor& input) {
  c10::impl::ExcludeDispatchKeyGuard no_autocast(c10::DispatchKey::AutocastCPU);
  return at::silu(input.to(at::kFloat));
}

}  // namespace

// In this file so that the registrations are linked wherever an AutocastScope is.
TORCH_LIBRARY_IMPL(aten, AutocastCPU, m) {
  m.impl("layer_norm", TORCH_FN(layer_norm_in_float));
  m.impl("silu", TORCH_FN(silu_in_float));
}

c10::ScalarType scalar_type_of(Precision precision) {
  switch (precision) {
    case Precision::kFloat32: return c10::ScalarType::Float;
    case Precision::kFloat16: return c10::ScalarType::Half;
    case Precision::kBFloat16: return c10::ScalarType::BFloat16;
    case Precision::kInt8: throw std::invalid_argument("int8 is not a floating-point type");
  }
  throw std::logic_error("scalar_type_of: unknown precision");
}

std::string why_bf16_is_slow() {
  if (!cpu_has_bf16()) return "this CPU has no bf16 instructions (AVX512-BF16 or AMX)";
  const OneDnnCap cap = onednn_cap();
  if (cap_is_below_bf16(cap.value))
    return fmt::format("{}={} keeps oneDNN from this CPU's bf16 instructions", cap.variable, cap.value);
  return "";
}

bool cpu_has_fast_bf16() { return why_bf16_is_slow().empty(); }

PrecisionChoice precision_for(Precision requested, const c10::Device& device, const std::string& bf16_slow) {
  if (device.is_cuda()) {
    if (requested == Precision::kInt8)
      throw std::invalid_argument("int8 runs on the CPU (LibTorch's quantised kernels); on a GPU, fp16 or bf16");
    return {requested, ""};
  }
  if (requested == Precision::kFloat16)
    throw std::invalid_argument("fp16 needs a GPU; on the CPU, bf16 is the mixed precision");
  if (requested == Precision::kBFloat16 && !bf16_slow.empty())
    return {Precision::kFloat32,
            fmt::format("bf16 was asked for, but {}, where it would run slower than fp32: fp32 instead", bf16_slow)};
  return {requested, ""};
}

AutocastScope::AutocastScope(Precision precision, const c10::Device& device)
    : active_(precision == Precision::kFloat16 || precision == Precision::kBFloat16), cuda_(device.is_cuda()) {
  if (!active_) return;
  const auto dtype = scalar_type_of(precision);
  if (cuda_) {
    was_enabled_ = at::autocast::is_enabled(), was_dtype_ = at::autocast::get_autocast_gpu_dtype();
    at::autocast::set_autocast_gpu_dtype(dtype);
    at::autocast::set_enabled(true);
  } else {
    was_enabled_ = at::autocast::is_cpu_enabled(), was_dtype_ = at::autocast::get_autocast_cpu_dtype();
    at::autocast::set_autocast_cpu_dtype(dtype);
    at::autocast::set_cpu_enabled(true);
  }
  at::autocast::increment_nesting();
}

AutocastScope::~AutocastScope() {
  if (!active_) return;
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  if (cuda_) {
    at::autocast::set_enabled(was_enabled_);
    at::autocast::set_autocast_gpu_dtype(was_dtype_);
  } else {
    at::autocast::set_cpu_enabled(was_enabled_);
    at::autocast::set_autocast_cpu_dtype(was_dtype_);
  }
}

}  // namespace ragrasp
