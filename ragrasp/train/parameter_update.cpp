#include "ragrasp/train/parameter_update.h"

#include <ATen/Parallel.h>
#include <ATen/Version.h>
#include <c10/util/string_utils.h>
#include <fmt/format.h>
#include <fmt/ranges.h>  // fmt::join, there from fmt 11

#include <cmath>
#include <stdexcept>
#include <string>

#include "ragrasp/core/cpu_features.h"

namespace ragrasp {
namespace {

// The loop below is compiled for AVX2 and FMA whatever the build's flags and runs only where the CPU has both
// (one_pass_available). This file is compiled without contracting a multiply and an add into one (CMakeLists.txt),
// so every rounding below is one that is written.

// Values a thread takes at least: below it the threads' start-up outweighs the work.
constexpr int64_t kGrainValues = 32768;

// AdamW's per-step constants, in float as LibTorch's kernels convert them.
struct AdamWTerms {
  float decay;  // 1 - lr weight_decay
  float beta1, one_minus_beta1, beta2, one_minus_beta2;
  float sqrt_correction2;  // sqrt(1 - beta2^step)
  float eps;
  float step_size;       // -lr / (1 - beta1^step)
  float gradient_scale;  // clipping's factor
  float average_weight;  // the weight average's lerp weight (used when an average is given)
};

// Values [0, n) of one parameter. Operator by operator, LibTorch computes: g.mul_(scale); p.mul_(decay);
// m.mul_(beta1).add_(g, 1 - beta1); v.mul_(beta2).addcmul_(g, g, 1 - beta2); d = (v.sqrt() / sqrt_correction2)
// .add_(eps); p.addcdiv_(m, d, step_size); a.lerp_(p, weight). Its kernels fuse add_'s and addcmul_'s last
// multiply-add and lerp_'s (a + weight (p - a) for a weight below 0.5, else p - (p - a) (1 - weight)), and so does
// this loop.
template <bool kAverage>
RAGRASP_AVX2 void adamw_values(float* __restrict p, const float* __restrict g, float* __restrict m, float* __restrict v,
                               float* __restrict a, int64_t n, const AdamWTerms& t) {
  const float scale = t.gradient_scale, decay = t.decay, b1 = t.beta1, c1 = t.one_minus_beta1, b2 = t.beta2,
              c2 = t.one_minus_beta2, root = t.sqrt_correction2, eps = t.eps, step = t.step_size, w = t.average_weight,
              rest = 1.0f - w;
  const bool low_weight = std::abs(w) < 0.5f;
  for (int64_t i = 0; i < n; ++i) {
    const float gi = g[i] * scale;
    const float mi = std::fma(gi, c1, m[i] * b1);
    const float vi = std::fma(c2 * gi, gi, v[i] * b2);
    const float denominator = std::sqrt(vi) / root + eps;
    const float pi = p[i] * decay + (step * mi) / denominator;
    m[i] = mi, v[i] = vi, p[i] = pi;
    if constexpr (kAverage) {
      const float towards = pi - a[i];
      a[i] = low_weight ? std::fma(w, towards, a[i]) : std::fma(-towards, rest, pi);
    }
  }
}

// Whether LibTorch's elementwise kernels here are its AVX2 or AVX-512 ones, whose rounding the loop above follows.
bool libtorch_kernels_fuse_multiply_adds() {
  const std::string config = at::show_config();
  const std::string key = "CPU capability usage: ";
  const auto at = config.find(key);
  if (at == std::string::npos) return false;
  const std::string used = config.substr(at + key.size(), 6);
  return used.rfind("AVX2", 0) == 0 || used.rfind("AVX512", 0) == 0;
}

bool one_pass_available() {
  static const bool has = cpu_has_avx2_fma() && libtorch_kernels_fuse_multiply_adds();
  return has;
}

// Whether the loop can run over the storage of `p` and its companions as one run of values: float32 on the CPU,
// dense, and each of the others (null: none) laid out as `p` is (a channels-last weight's gradient and state are
// channels-last too).
bool one_pass_applies(const torch::Tensor& p, std::initializer_list<const torch::Tensor*> others) {
  if (!one_pass_available() || !p.device().is_cpu() || p.scalar_type() != torch::kFloat ||
      !p.is_non_overlapping_and_dense())
    return false;
  for (const torch::Tensor* t : others)
    if (t && (t->scalar_type() != torch::kFloat || !t->device().is_cpu() || t->sizes() != p.sizes() ||
              t->strides() != p.strides()))
      return false;
  return true;
}

void one_pass(torch::Tensor& p, const torch::Tensor& g, torch::Tensor& m, torch::Tensor& v, const torch::Tensor* a,
              const AdamWTerms& terms) {
  float *pp = p.data_ptr<float>(), *mp = m.data_ptr<float>(), *vp = v.data_ptr<float>();
  const float* gp = g.data_ptr<float>();
  float* ap = a ? a->data_ptr<float>() : nullptr;
  at::parallel_for(0, p.numel(), kGrainValues, [&](int64_t begin, int64_t end) {
    if (ap)
      adamw_values<true>(pp + begin, gp + begin, mp + begin, vp + begin, ap + begin, end - begin, terms);
    else
      adamw_values<false>(pp + begin, gp + begin, mp + begin, vp + begin, nullptr, end - begin, terms);
  });
}

// LibTorch's operators, in the order clip_grad_norm_, AdamW::step and the weight average run them.
void operator_pass(torch::Tensor& p, torch::Tensor g, torch::Tensor& m, torch::Tensor& v, const torch::Tensor* a,
                   const torch::optim::AdamWOptions& options, double sqrt_correction2, double step_size,
                   float gradient_scale, float average_weight) {
  const auto [beta1, beta2] = options.betas();
  if (gradient_scale != 1.0f) g = g * gradient_scale;
  if (options.weight_decay() != 0) p.mul_(1 - options.lr() * options.weight_decay());
  m.mul_(beta1).add_(g, 1 - beta1);
  v.mul_(beta2).addcmul_(g, g, 1 - beta2);
  p.addcdiv_(m, (v.sqrt() / sqrt_correction2).add_(options.eps()), step_size);
  if (a) a->lerp_(p, average_weight);
}

}  // namespace

float clip_factor(const std::vector<torch::Tensor>& parameters, double max_norm) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> norms;
  for (const torch::Tensor& p : parameters)
    if (p.grad().defined()) norms.push_back(p.grad().norm(2));
  if (norms.empty()) return 1.0f;
  const torch::Tensor total = norms.size() == 1 ? norms[0] : torch::stack(norms).norm(2);
  return torch::clamp(max_norm / (total + 1e-6), c10::nullopt, 1.0).item<float>();
}

void update_parameters(torch::optim::AdamW& optimizer, float gradient_scale, const AverageStep* average) {
  torch::NoGradGuard no_grad;
  std::size_t count = 0;
  for (const auto& group : optimizer.param_groups()) count += group.params().size();
  if (average && average->parameters.size() != count)
    throw std::invalid_argument(
        fmt::format("weight average: {} parameters against the optimiser's {}", average->parameters.size(), count));
  const float average_weight = average ? average->weight : 0.0f;
  std::size_t index = 0;
  for (auto& group : optimizer.param_groups()) {
    const auto& options = static_cast<const torch::optim::AdamWOptions&>(group.options());
    if (options.amsgrad()) throw std::invalid_argument("the one-pass AdamW has no amsgrad");
    const auto [beta1, beta2] = options.betas();
    for (torch::Tensor& p : group.params()) {
      const torch::Tensor* a = nullptr;
      if (average) {
        a = &average->parameters[index];
        if (a->sizes() != p.sizes())
          throw std::invalid_argument(fmt::format("weight average: parameter {} of shape {} against {}", index,
                                                  fmt::join(a->sizes(), "x"), fmt::join(p.sizes(), "x")));
      }
      ++index;
      const torch::Tensor& g = p.grad();
      if (!g.defined()) {
        if (a) a->lerp_(p, average_weight);
        continue;
      }
      // The optimiser's record of `p`, created as AdamW::step creates it (so that its checkpoints read as ever).
      const std::string key = c10::guts::to_string(p.unsafeGetTensorImpl());
      auto& slot = optimizer.state()[key];
      if (!slot) {
        auto fresh = std::make_unique<torch::optim::AdamWParamState>();
        fresh->step(0);
        fresh->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        fresh->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
        slot = std::move(fresh);
      }
      auto& state = static_cast<torch::optim::AdamWParamState&>(*slot);
      state.step(state.step() + 1);
      const double correction1 = 1 - std::pow(beta1, state.step());
      const double sqrt_correction2 = std::sqrt(1 - std::pow(beta2, state.step()));
      const double step_size = -options.lr() / correction1;
      torch::Tensor& m = state.exp_avg();
      torch::Tensor& v = state.exp_avg_sq();
      if (one_pass_applies(p, {&g, &m, &v, a})) {
        const AdamWTerms terms{static_cast<float>(1 - options.lr() * options.weight_decay()),
                               static_cast<float>(beta1),
                               static_cast<float>(1 - beta1),
                               static_cast<float>(beta2),
                               static_cast<float>(1 - beta2),
                               static_cast<float>(sqrt_correction2),
                               static_cast<float>(options.eps()),
                               static_cast<float>(step_size),
                               gradient_scale,
                               average_weight};
        one_pass(p, g, m, v, a, terms);
      } else {
        operator_pass(p, g, m, v, a, options, sqrt_correction2, step_size, gradient_scale, average_weight);
      }
    }
  }
}

}  // namespace ragrasp
