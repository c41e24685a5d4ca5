#include "ragrasp/deploy/int8_kernels.h"

#include <ATen/Parallel.h>
#include <torch/library.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <mutex>
#include <tuple>

#include <torch/csrc/jit/passes/dead_code_elimination.h>
#include <torch/csrc/jit/passes/subgraph_rewrite.h>

namespace ragrasp {

namespace {

constexpr int64_t kGrain = 16384;  // elements per task of torch's pool

bool per_tensor_uint8(const torch::Tensor& q) {
  return q.is_quantized() && q.device().is_cpu() && q.scalar_type() == torch::kQUInt8 &&
         q.qscheme() == torch::kPerTensorAffine;
}

// ATen's quantized::mul (it has no C++ function of its own).
torch::Tensor quantized_mul(const torch::Tensor& a, const torch::Tensor& b, double scale, int64_t zero_point) {
  static const auto mul = c10::Dispatcher::singleton()
                              .findSchemaOrThrow("quantized::mul", "")
                              .typed<at::Tensor(at::Tensor, at::Tensor, double, int64_t)>();
  return mul.call(a, b, scale, zero_point);
}

// The SiLU table of an input and an output quantisation, made once per pair: quantized::mul builds a oneDNN
// primitive per call, which would cost more than the lookups.
torch::Tensor silu_table(const torch::Tensor& q, double scale, int64_t zero_point) {
  static std::mutex mutex;
  static std::map<std::tuple<double, int64_t, double, int64_t>, torch::Tensor> tables;
  const auto key = std::make_tuple(q.q_scale(), q.q_zero_point(), scale, zero_point);
  const std::lock_guard<std::mutex> lock(mutex);
  auto it = tables.find(key);
  if (it == tables.end()) {
    const torch::Tensor levels =
        at::_make_per_tensor_quantized_tensor(torch::arange(256, torch::kUInt8), q.q_scale(), q.q_zero_point());
    it = tables.emplace(key, quantized_mul(levels, at::sigmoid(levels), scale, zero_point).int_repr().contiguous())
             .first;
  }
  return it->second;
}

const uint8_t* bytes_of(const torch::Tensor& q) { return reinterpret_cast<const uint8_t*>(q.data_ptr<c10::quint8>()); }
uint8_t* bytes_of(torch::Tensor& q) { return reinterpret_cast<uint8_t*>(q.data_ptr<c10::quint8>()); }

torch::Tensor empty_uint8_like(const torch::Tensor& like, double scale, int64_t zero_point) {
  return at::_empty_affine_quantized(like.sizes(), like.options().dtype(torch::kQUInt8), scale, zero_point,
                                     like.suggest_memory_format());
}

}  // namespace

torch::Tensor quantize_to_uint8(const torch::Tensor& x, double scale, int64_t zero_point, c10::ScalarType dtype) {
  if (dtype != torch::kQUInt8 || !x.device().is_cpu() || x.scalar_type() != torch::kFloat ||
      !x.is_contiguous(x.suggest_memory_format()))
    return at::quantize_per_tensor(x, scale, zero_point, dtype);
  torch::Tensor q = empty_uint8_like(x, scale, zero_point);
  const float* in = x.data_ptr<float>();
  uint8_t* out = bytes_of(q);
  const float inverse = 1.0f / static_cast<float>(scale), zero = static_cast<float>(zero_point);
  at::parallel_for(0, x.numel(), kGrain, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      // Adding and taking away 1.5 * 2^23 rounds to the nearest integer, ties to even, as std::nearbyint does in
      // the default rounding mode, for |t| < 2^22 (the clamp keeps it there; it cannot change the result).
      const float t = std::min(std::max(in[i] * inverse, -4.0e6f), 4.0e6f);
      const float rounded = (t + 12582912.0f) - 12582912.0f;
      out[i] = static_cast<uint8_t>(std::min(std::max(zero + rounded, 0.0f), 255.0f));
    }
  });
  return q;
}

torch::Tensor dequantize_uint8(const torch::Tensor& strided) {
  if (!per_tensor_uint8(strided)) return strided.dequantize();
  const torch::Tensor q = strided.contiguous(strided.suggest_memory_format());
  torch::Tensor x = torch::empty(q.sizes(), torch::TensorOptions().dtype(torch::kFloat), q.suggest_memory_format());
  const uint8_t* in = bytes_of(q);
  float* out = x.data_ptr<float>();
  const float scale = static_cast<float>(q.q_scale());
  const int32_t zero = static_cast<int32_t>(q.q_zero_point());
  at::parallel_for(0, q.numel(), kGrain, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) out[i] = static_cast<float>(static_cast<int32_t>(in[i]) - zero) * scale;
  });
  return x;
}

torch::Tensor quantized_silu(const torch::Tensor& strided, double scale, int64_t zero_point) {
  if (!per_tensor_uint8(strided)) return quantized_mul(strided, at::sigmoid(strided), scale, zero_point);
  const torch::Tensor q = strided.contiguous(strided.suggest_memory_format());
  const torch::Tensor table = silu_table(q, scale, zero_point);
  const uint8_t* lut = table.data_ptr<uint8_t>();
  torch::Tensor out = empty_uint8_like(q, scale, zero_point);
  const uint8_t* in = bytes_of(q);
  uint8_t* o = bytes_of(out);
  at::parallel_for(0, q.numel(), kGrain, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) o[i] = lut[in[i]];
  });
  return out;
}

int use_int8_kernels(const std::shared_ptr<torch::jit::Graph>& graph) {
  torch::jit::SubgraphRewriter rewriter;
  rewriter.RegisterRewritePattern(R"IR(
graph(%q, %scale, %zero_point):
  %s = aten::sigmoid(%q)
  %r = quantized::mul(%q, %s, %scale, %zero_point)
  return (%r))IR",
                                  R"IR(
graph(%q, %scale, %zero_point):
  %r = ragrasp_inference::quantized_silu(%q, %scale, %zero_point)
  return (%r))IR");
  rewriter.RegisterRewritePattern(R"IR(
graph(%x, %scale, %zero_point, %dtype):
  %r = aten::quantize_per_tensor(%x, %scale, %zero_point, %dtype)
  return (%r))IR",
                                  R"IR(
graph(%x, %scale, %zero_point, %dtype):
  %r = ragrasp_inference::quantize_to_uint8(%x, %scale, %zero_point, %dtype)
  return (%r))IR");
  rewriter.RegisterRewritePattern(R"IR(
graph(%q):
  %r = aten::dequantize(%q)
  return (%r))IR",
                                  R"IR(
graph(%q):
  %r = ragrasp_inference::dequantize_uint8(%q)
  return (%r))IR");
  auto g = graph;
  rewriter.runOnGraph(g);
  torch::jit::EliminateDeadCode(graph);
  int replaced = 0;
  for (const torch::jit::Node* n : graph->nodes())
    replaced += std::string(n->kind().toQualString()).rfind("ragrasp_inference::", 0) == 0 &&
                n->kind().toQualString() != std::string("ragrasp_inference::attention");
  return replaced;
}

TORCH_LIBRARY_FRAGMENT(ragrasp_inference, m) {
  m.def("quantize_to_uint8(Tensor x, float scale, int zero_point, ScalarType dtype) -> Tensor", &quantize_to_uint8);
  m.def("dequantize_uint8(Tensor q) -> Tensor", &dequantize_uint8);
  m.def("quantized_silu(Tensor q, float scale, int zero_point) -> Tensor", &quantized_silu);
}

}  // namespace ragrasp
