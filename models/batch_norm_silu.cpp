#include "models/batch_norm_silu.h"

#include "models/batch_norm.h"
#include "ragrasp/core/cpu_features.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace ragrasp::models {
namespace {

// The kernels see a channels-last activation as `rows` rows of `c` channels. Each loop over a row's channels is
// written so that the compiler vectorises it (one lane a channel); the functions marked RAGRASP_AVX2 are compiled
// for AVX2 and FMA whatever the build's flags, and run only where the CPU has both (batch_norm_silu_available).

// Rows summed in float before they are added to the double totals: short enough that a block's float sum
// keeps its precision, long enough that the double additions cost nothing.
constexpr int64_t kBlockRows = 64;
// Values a thread takes at least: below it the threads' start-up outweighs the work.
constexpr int64_t kGrainValues = 32768;

int64_t grain_rows(int64_t c) { return std::max<int64_t>(1, kGrainValues / c); }

// exp(v) for v in [-87, 88] (clamped there) to about 2 ulp: Cephes' expf, branch-free so that it vectorises.
RAGRASP_AVX2 inline float exp_polynomial(float v) {
  v = std::min(std::max(v, -87.0f), 88.0f);
  // n = round(v / ln 2): adding 1.5 * 2^23 leaves no fraction bits (GCC does not vectorise std::floor here).
  const float n = (v * 1.44269504088896341f + 12582912.0f) - 12582912.0f;
  float r = std::fma(n, -0.693359375f, v);
  r = std::fma(n, 2.12194440e-4f, r);
  float p = 1.9875691500e-4f;
  p = std::fma(p, r, 1.3981999507e-3f);
  p = std::fma(p, r, 8.3334519073e-3f);
  p = std::fma(p, r, 4.1665795894e-2f);
  p = std::fma(p, r, 1.6666665459e-1f);
  p = std::fma(p, r, 5.0000001201e-1f);
  p = std::fma(p, r * r, r) + 1.0f;
  const int32_t bits = (static_cast<int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

RAGRASP_AVX2 inline float sigmoid(float z) { return 1.0f / (1.0f + exp_polynomial(-z)); }

// Adds, for each channel, the sums over rows [begin, end) of the two per-row terms that `terms(r, t1, t2)` adds
// to t1[0, c) and t2[0, c), into sums[0, c) and sums[c, 2c): kBlockRows rows at a time in float (`block`, 2c
// floats), each block then added in double.
template <typename RowTerms>
RAGRASP_AVX2 void accumulate_in_blocks(const RowTerms& terms, int64_t c, int64_t begin, int64_t end, double* sums,
                                       float* block) {
  for (int64_t r0 = begin; r0 < end; r0 += kBlockRows) {
    std::fill(block, block + 2 * c, 0.0f);
    for (int64_t r = r0; r < std::min(end, r0 + kBlockRows); ++r) terms(r, block, block + c);
    for (int64_t j = 0; j < 2 * c; ++j) sums[j] += block[j];
  }
}

// The terms of the batch's moments: x - shift and its square. Shifting by a value of the channel keeps the
// variance's subtraction from cancelling.
struct MomentTerms {
  const float* x;
  const float* shift;
  int64_t c;
  RAGRASP_AVX2 void operator()(int64_t r, float* t1, float* t2) const {
    const float* row = x + r * c;
#pragma omp simd
    for (int64_t j = 0; j < c; ++j) {
      const float d = row[j] - shift[j];
      t1[j] += d;
      t2[j] = std::fma(d, d, t2[j]);
    }
  }
};

// y = silu(x * scale + offset), per channel.
RAGRASP_AVX2 void normalise_activate(const float* x, float* y, int64_t c, int64_t begin, int64_t end,
                                     const float* scale, const float* offset) {
  for (int64_t r = begin; r < end; ++r) {
    const float* in = x + r * c;
    float* out = y + r * c;
#pragma omp simd
    for (int64_t j = 0; j < c; ++j) {
      const float z = std::fma(in[j], scale[j], offset[j]);
      out[j] = z * sigmoid(z);
    }
  }
}

// The gradient of silu at z = x * scale + offset, times dy.
RAGRASP_AVX2 inline float silu_gradient(float x, float dy, float scale, float offset) {
  const float z = std::fma(x, scale, offset);
  const float s = sigmoid(z);
  return dy * s * std::fma(z, 1.0f - s, 1.0f);
}

// Writes dz, the gradient at BatchNorm's output, to `dz`, with the terms of BatchNorm's two reductions: dz and
// dz * (x - mean).
struct OutputGradientTerms {
  const float* x;
  const float* dy;
  float* dz;
  const float* scale;
  const float* offset;
  const float* mean;
  int64_t c;
  RAGRASP_AVX2 void operator()(int64_t r, float* t1, float* t2) const {
    const float* in = x + r * c;
    const float* grad = dy + r * c;
    float* out = dz + r * c;
#pragma omp simd
    for (int64_t j = 0; j < c; ++j) {
      const float g = silu_gradient(in[j], grad[j], scale[j], offset[j]);
      out[j] = g;
      t1[j] += g;
      t2[j] = std::fma(g, in[j] - mean[j], t2[j]);
    }
  }
};

// dz <- dz * k + x * kx + k0, per channel: BatchNorm's input gradient, its coefficients folded.
RAGRASP_AVX2 void input_gradient(const float* x, float* dz, int64_t c, int64_t begin, int64_t end, const float* k,
                                 const float* kx, const float* k0) {
  for (int64_t r = begin; r < end; ++r) {
    const float* in = x + r * c;
    float* g = dz + r * c;
#pragma omp simd
    for (int64_t j = 0; j < c; ++j) g[j] = std::fma(g[j], k[j], std::fma(in[j], kx[j], k0[j]));
  }
}

// Runs `accumulate(begin, end, sums, block)` over the rows in one chunk a thread, each chunk with sums of its
// own, and returns the per-channel totals (2c doubles). The chunks depend on the thread count only, so that the
// result does not depend on which thread ran which.
template <typename Accumulate>
std::vector<double> reduce_rows(int64_t rows, int64_t c, const Accumulate& accumulate) {
  const int64_t chunks = std::max<int64_t>(1, std::min<int64_t>(at::get_num_threads(), rows / grain_rows(c)));
  const int64_t chunk_rows = (rows + chunks - 1) / chunks;
  std::vector<double> partial(static_cast<size_t>(chunks * 2 * c), 0.0);
  at::parallel_for(0, chunks, 1, [&](int64_t first, int64_t last) {
    std::vector<float> block(2 * c);
    for (int64_t k = first; k < last; ++k)
      accumulate(k * chunk_rows, std::min(rows, (k + 1) * chunk_rows), partial.data() + k * 2 * c, block.data());
  });
  std::vector<double> total(2 * c, 0.0);
  for (int64_t k = 0; k < chunks; ++k)
    for (int64_t j = 0; j < 2 * c; ++j) total[j] += partial[k * 2 * c + j];
  return total;
}

// Adds `values` over the ranks, in place, when synchronised.
void sum_over_ranks(BatchNormSync* sync, std::vector<double>& values) {
  if (sync == nullptr) return;
  const auto local = torch::from_blob(values.data(), {static_cast<int64_t>(values.size())}, torch::kDouble);
  const auto total = sync->all_reduce_sum(local).contiguous();
  std::copy(total.data_ptr<double>(), total.data_ptr<double>() + total.numel(), values.begin());
}

torch::Tensor channel_vector(const std::vector<float>& values) {
  return torch::from_blob(const_cast<float*>(values.data()), {static_cast<int64_t>(values.size())}, torch::kFloat)
      .clone();
}

class BatchNormSiLU : public torch::autograd::Function<BatchNormSiLU> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& input,
                               const torch::Tensor& weight, const torch::Tensor& bias,
                               const torch::Tensor& running_mean, const torch::Tensor& running_var, double momentum,
                               double eps, BatchNormSync* sync) {
    const auto x = input.contiguous(torch::MemoryFormat::ChannelsLast);
    const int64_t c = x.size(1);
    const int64_t rows = x.numel() / c;
    const float* xp = x.data_ptr<float>();
    // A value of each channel: the first row, or when synchronised the running mean, which every rank holds.
    const auto running = running_mean.contiguous();
    const float* shift_from = sync ? running.data_ptr<float>() : xp;
    const std::vector<float> shift(shift_from, shift_from + c);
    const MomentTerms terms{xp, shift.data(), c};
    auto sums = reduce_rows(rows, c, [&](int64_t begin, int64_t end, double* s, float* block) {
      accumulate_in_blocks(terms, c, begin, end, s, block);
    });

    sums.push_back(static_cast<double>(rows));  // the rows, summed over the ranks with the moments
    sum_over_ranks(sync, sums);
    const double n = sums.back();

    const auto w = weight.contiguous();
    const auto b = bias.contiguous();
    const float* wp = w.data_ptr<float>();
    const float* bp = b.data_ptr<float>();
    std::vector<float> mean(c), invstd(c), var(c), scale(c), offset(c);
    for (int64_t j = 0; j < c; ++j) {
      const double m = sums[j] / n;
      const double v = std::max(sums[c + j] / n - m * m, 0.0);
      mean[j] = static_cast<float>(shift[j] + m);
      var[j] = static_cast<float>(v);
      invstd[j] = static_cast<float>(1.0 / std::sqrt(v + eps));
      scale[j] = wp[j] * invstd[j];
      offset[j] = bp[j] - mean[j] * scale[j];
    }
    {
      const auto batch_mean = channel_vector(mean);
      const auto unbiased_var = channel_vector(var) * (n / (n - 1));
      running_mean.mul_(1 - momentum).add_(batch_mean, momentum);
      running_var.mul_(1 - momentum).add_(unbiased_var, momentum);
    }

    auto y = torch::empty_like(x, x.options(), torch::MemoryFormat::ChannelsLast);
    float* yp = y.data_ptr<float>();
    at::parallel_for(0, rows, grain_rows(c), [&](int64_t begin, int64_t end) {
      normalise_activate(xp, yp, c, begin, end, scale.data(), offset.data());
    });
    ctx->saved_data["sync"] = reinterpret_cast<int64_t>(sync);
    ctx->saved_data["rows"] = n;
    ctx->save_for_backward(
        {x, w, channel_vector(mean), channel_vector(invstd), channel_vector(scale), channel_vector(offset)});
    return y;
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grad_outputs) {
    const auto saved = ctx->get_saved_variables();
    const auto& x = saved[0];
    const float* xp = x.data_ptr<float>();
    const float* wp = saved[1].data_ptr<float>();
    const float* mean = saved[2].data_ptr<float>();
    const float* invstd = saved[3].data_ptr<float>();
    const float* scale = saved[4].data_ptr<float>();  // weight * invstd, rounded to float
    const float* offset = saved[5].data_ptr<float>();
    const auto dy = grad_outputs[0].to(torch::kFloat).contiguous(torch::MemoryFormat::ChannelsLast);
    const float* dyp = dy.data_ptr<float>();
    const int64_t c = x.size(1);
    const int64_t rows = x.numel() / c;

    auto dx = torch::empty_like(x, x.options(), torch::MemoryFormat::ChannelsLast);
    float* dxp = dx.data_ptr<float>();
    const OutputGradientTerms terms{xp, dyp, dxp, scale, offset, mean, c};
    const auto local = reduce_rows(rows, c, [&](int64_t begin, int64_t end, double* s, float* block) {
      accumulate_in_blocks(terms, c, begin, end, s, block);
    });
    // The weight's and bias's gradients are this rank's sums; the input's needs those of the whole batch.
    auto sums = local;
    sum_over_ranks(reinterpret_cast<BatchNormSync*>(ctx->saved_data["sync"].toInt()), sums);
    const double n = ctx->saved_data["rows"].toDouble();  // the rows of every rank, as forward summed them

    // dx = w * invstd * (dz - mean(dz) - xhat * mean(dz * xhat)), xhat = (x - mean) * invstd.
    std::vector<float> dweight(c), dbias(c), k(c), kx(c), k0(c);
    for (int64_t j = 0; j < c; ++j) {
      const double is = invstd[j];
      const double mean_dz = sums[j] / n;
      const double mean_dz_xhat = sums[c + j] * is / n;
      const double kj = wp[j] * is;
      dbias[j] = static_cast<float>(local[j]);
      dweight[j] = static_cast<float>(local[c + j] * is);
      k[j] = static_cast<float>(kj);
      kx[j] = static_cast<float>(-kj * is * mean_dz_xhat);
      k0[j] = static_cast<float>(kj * (mean[j] * is * mean_dz_xhat - mean_dz));
    }
    at::parallel_for(0, rows, grain_rows(c), [&](int64_t begin, int64_t end) {
      input_gradient(xp, dxp, c, begin, end, k.data(), kx.data(), k0.data());
    });
    return {dx, channel_vector(dweight), channel_vector(dbias), {}, {}, {}, {}, {}};
  }
};

}  // namespace

bool batch_norm_silu_available() { return cpu_has_avx2_fma(); }

bool batch_norm_silu_applies(const torch::Tensor& x) {
  return batch_norm_silu_available() && x.dim() == 4 && x.device().is_cpu() && x.scalar_type() == torch::kFloat &&
         x.is_contiguous(torch::MemoryFormat::ChannelsLast) && x.size(1) > 0 && x.numel() / x.size(1) > 1;
}

torch::Tensor batch_norm_silu_training(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                       const torch::Tensor& running_mean, const torch::Tensor& running_var,
                                       double momentum, double eps, BatchNormSync* sync) {
  TORCH_CHECK(batch_norm_silu_applies(x),
              "batch_norm_silu_training: not a float32 channels-last CPU activation: ", x.sizes());
  return BatchNormSiLU::apply(x, weight, bias, running_mean, running_var, momentum, eps, sync);
}

}  // namespace ragrasp::models
