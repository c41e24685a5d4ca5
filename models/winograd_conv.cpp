#include "models/winograd_conv.h"

#include "ragrasp/core/cpu_features.h"

#include <ATen/Parallel.h>
#include <ATen/autocast_mode.h>
#include <torch/csrc/jit/frontend/tracer.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <vector>

namespace ragrasp::models {
namespace {

// F(2x2, 3x3) with the points 0, 1, -1 and infinity. A tile is a 4 x 4 window of the zero-padded input whose
// 2 x 2 outputs start at (2i, 2j); its 16 transformed values are indexed xi = 4 r + s.
//   input:  B^T d B,  B^T = [1 0 -1 0; 0 1 1 0; 0 -1 1 0; 0 1 0 -1]
//   kernel: G g G^T,  G = [1 0 0; 1/2 1/2 1/2; 1/2 -1/2 1/2; 0 0 1]
//   output: A^T m A,  A^T = [1 1 1 0; 0 1 -1 -1]
// Each kernel below loops over a pixel's channels, contiguous in channels-last memory, so that the compiler
// vectorises it; they are compiled for AVX2 and FMA and run only where the CPU has both.
constexpr int kPoints = 16;

struct Tiles {
  int64_t n, h, w, rows, cols;  // images, the image's height and width, tiles down and across
  int64_t count() const { return n * rows * cols; }
};

Tiles tiles_of(const torch::Tensor& t) {
  const int64_t h = t.size(2), w = t.size(3);
  return {t.size(0), h, w, (h + 1) / 2, (w + 1) / 2};
}

// Tiles in a thread's share: enough work that starting a thread pays.
int64_t grain_tiles(int64_t channels) { return std::max<int64_t>(1, 2048 / std::max<int64_t>(channels, 1)); }

// v[xi] = (B^T d B)[xi] over c channels, d the tile's 16 input pixels (a zero row outside the image); q: 16 c scratch.
RAGRASP_AVX2 void transform_input_tile(const float* const* d, int64_t c, float* __restrict q, float* const* v) {
  for (int s = 0; s < 4; ++s) {
    const float* __restrict d0 = d[s], * __restrict d1 = d[4 + s], * __restrict d2 = d[8 + s], * __restrict d3 = d[12 + s];
    float* __restrict q0 = q + s * c, * __restrict q1 = q + (4 + s) * c, * __restrict q2 = q + (8 + s) * c, * __restrict q3 = q + (12 + s) * c;
    for (int64_t k = 0; k < c; ++k) {
      q0[k] = d0[k] - d2[k];
      q1[k] = d1[k] + d2[k];
      q2[k] = d2[k] - d1[k];
      q3[k] = d1[k] - d3[k];
    }
  }
  for (int r = 0; r < 4; ++r) {
    const float* __restrict a0 = q + (4 * r) * c, * __restrict a1 = q + (4 * r + 1) * c, * __restrict a2 = q + (4 * r + 2) * c, * __restrict a3 = q + (4 * r + 3) * c;
    float* __restrict v0 = v[4 * r], * __restrict v1 = v[4 * r + 1], * __restrict v2 = v[4 * r + 2], * __restrict v3 = v[4 * r + 3];
    for (int64_t k = 0; k < c; ++k) {
      v0[k] = a0[k] - a2[k];
      v1[k] = a1[k] + a2[k];
      v2[k] = a2[k] - a1[k];
      v3[k] = a1[k] - a3[k];
    }
  }
}

// The 2 x 2 outputs (A^T m A) of a tile over c channels; y[k] null for an output outside the image; q: 8 c scratch.
RAGRASP_AVX2 void transform_output_tile(const float* const* m, int64_t c, float* __restrict q, float* const* y) {
  for (int s = 0; s < 4; ++s) {
    const float* __restrict m0 = m[s], * __restrict m1 = m[4 + s], * __restrict m2 = m[8 + s], * __restrict m3 = m[12 + s];
    float* __restrict q0 = q + s * c, * __restrict q1 = q + (4 + s) * c;
    for (int64_t k = 0; k < c; ++k) {
      q0[k] = m0[k] + m1[k] + m2[k];
      q1[k] = m1[k] - m2[k] - m3[k];
    }
  }
  for (int r = 0; r < 2; ++r) {
    const float* __restrict a0 = q + (4 * r) * c, * __restrict a1 = q + (4 * r + 1) * c, * __restrict a2 = q + (4 * r + 2) * c, * __restrict a3 = q + (4 * r + 3) * c;
    if (float* __restrict y0 = y[2 * r])
      for (int64_t k = 0; k < c; ++k) y0[k] = a0[k] + a1[k] + a2[k];
    if (float* __restrict y1 = y[2 * r + 1])
      for (int64_t k = 0; k < c; ++k) y1[k] = a1[k] - a2[k] - a3[k];
  }
}

// The transpose of the output transform, A o A^T, of a tile's 2 x 2 output gradients o (a zero row outside the
// image) over c channels: the output gradient in the transformed domain. q: 8 c scratch. A o = (o0, o0 + o1,
// o0 - o1, -o1) down each column, then the same along each row.
RAGRASP_AVX2 void transform_gradient_tile(const float* const* o, int64_t c, float* __restrict q, float* const* g) {
  for (int s = 0; s < 2; ++s) {
    const float* __restrict o0 = o[s], * __restrict o1 = o[2 + s];
    float* __restrict q0 = q + s * c, * __restrict q1 = q + (2 + s) * c, * __restrict q2 = q + (4 + s) * c, * __restrict q3 = q + (6 + s) * c;
    for (int64_t k = 0; k < c; ++k) {
      q0[k] = o0[k];
      q1[k] = o0[k] + o1[k];
      q2[k] = o0[k] - o1[k];
      q3[k] = -o1[k];
    }
  }
  for (int r = 0; r < 4; ++r) {
    const float* __restrict a0 = q + (2 * r) * c, * __restrict a1 = q + (2 * r + 1) * c;
    float* __restrict g0 = g[4 * r], * __restrict g1 = g[4 * r + 1], * __restrict g2 = g[4 * r + 2], * __restrict g3 = g[4 * r + 3];
    for (int64_t k = 0; k < c; ++k) {
      g0[k] = a0[k];
      g1[k] = a0[k] + a1[k];
      g2[k] = a0[k] - a1[k];
      g3[k] = -a1[k];
    }
  }
}

// The transformed tiles [16, tiles, C] of a channels-last activation t [N, C, H, W].
torch::Tensor transformed_input(const torch::Tensor& t) {
  const Tiles g = tiles_of(t);
  const int64_t c = t.size(1), count = g.count();
  torch::Tensor v = torch::empty({kPoints, count, c}, t.options().memory_format(torch::MemoryFormat::Contiguous));
  const float* src = t.data_ptr<float>();
  float* dst = v.data_ptr<float>();
  at::parallel_for(0, count, grain_tiles(c), [&](int64_t begin, int64_t end) {
    const std::vector<float> zero(c, 0.f);
    std::vector<float> scratch(kPoints * c);
    const float* d[kPoints];
    float* out[kPoints];
    for (int64_t tile = begin; tile < end; ++tile) {
      const int64_t n = tile / (g.rows * g.cols), i = tile / g.cols % g.rows, j = tile % g.cols;
      for (int r = 0; r < 4; ++r)
        for (int s = 0; s < 4; ++s) {
          const int64_t y = 2 * i - 1 + r, x = 2 * j - 1 + s;
          const bool inside = y >= 0 && y < g.h && x >= 0 && x < g.w;
          d[4 * r + s] = inside ? src + ((n * g.h + y) * g.w + x) * c : zero.data();
          out[4 * r + s] = dst + ((4 * r + s) * count + tile) * c;
        }
      transform_input_tile(d, c, scratch.data(), out);
    }
  });
  return v;
}

// The output gradient go [N, C, H, W] (channels-last) in the transformed domain, [16, tiles, C].
torch::Tensor transformed_gradient(const torch::Tensor& go) {
  const Tiles g = tiles_of(go);
  const int64_t c = go.size(1), count = g.count();
  torch::Tensor v = torch::empty({kPoints, count, c}, go.options().memory_format(torch::MemoryFormat::Contiguous));
  const float* src = go.data_ptr<float>();
  float* dst = v.data_ptr<float>();
  at::parallel_for(0, count, grain_tiles(c), [&](int64_t begin, int64_t end) {
    const std::vector<float> zero(c, 0.f);
    std::vector<float> scratch(8 * c);
    const float* o[4];
    float* out[kPoints];
    for (int64_t tile = begin; tile < end; ++tile) {
      const int64_t n = tile / (g.rows * g.cols), i = tile / g.cols % g.rows, j = tile % g.cols;
      for (int r = 0; r < 2; ++r)
        for (int s = 0; s < 2; ++s) {
          const int64_t y = 2 * i + r, x = 2 * j + s;
          o[2 * r + s] = y < g.h && x < g.w ? src + ((n * g.h + y) * g.w + x) * c : zero.data();
        }
      for (int k = 0; k < kPoints; ++k) out[k] = dst + (k * count + tile) * c;
      transform_gradient_tile(o, c, scratch.data(), out);
    }
  });
  return v;
}

// The activation [N, C, H, W] (channels-last, C = m's last size) whose transformed tiles are m [16, tiles, C].
torch::Tensor output_of(const torch::Tensor& m, const Tiles& g) {
  const int64_t c = m.size(2), count = g.count();
  torch::Tensor y = torch::empty({g.n, c, g.h, g.w}, m.options().memory_format(torch::MemoryFormat::ChannelsLast));
  const float* src = m.data_ptr<float>();
  float* dst = y.data_ptr<float>();
  at::parallel_for(0, count, grain_tiles(c), [&](int64_t begin, int64_t end) {
    std::vector<float> scratch(8 * c);
    const float* in[kPoints];
    float* out[4];
    for (int64_t tile = begin; tile < end; ++tile) {
      const int64_t n = tile / (g.rows * g.cols), i = tile / g.cols % g.rows, j = tile % g.cols;
      for (int k = 0; k < kPoints; ++k) in[k] = src + (k * count + tile) * c;
      for (int r = 0; r < 2; ++r)
        for (int s = 0; s < 2; ++s) {
          const int64_t yy = 2 * i + r, xx = 2 * j + s;
          out[2 * r + s] = yy < g.h && xx < g.w ? dst + ((n * g.h + yy) * g.w + xx) * c : nullptr;
        }
      transform_output_tile(in, c, scratch.data(), out);
    }
  });
  return y;
}

// G k down the columns of a 3 x 3 block of rows (k[3 r + col], each n long) into t[3 r' + col] for r' < 4:
// (a, b, e) -> (a, (a + b + e) / 2, (a - b + e) / 2, e).
RAGRASP_AVX2 void kernel_columns(const float* const* k, int64_t n, float* const* t) {
  for (int col = 0; col < 3; ++col) {
    const float* __restrict a = k[col], * __restrict b = k[3 + col], * __restrict e = k[6 + col];
    float* __restrict t0 = t[col], * __restrict t1 = t[3 + col], * __restrict t2 = t[6 + col], * __restrict t3 = t[9 + col];
    for (int64_t i = 0; i < n; ++i) {
      t0[i] = a[i];
      t1[i] = 0.5f * (a[i] + b[i] + e[i]);
      t2[i] = 0.5f * (a[i] - b[i] + e[i]);
      t3[i] = e[i];
    }
  }
}

// The same along the rows of t (4 rows of 3) into u[4 r + s].
RAGRASP_AVX2 void kernel_rows(const float* const* t, int64_t n, float* const* u) {
  for (int r = 0; r < 4; ++r) {
    const float* __restrict a = t[3 * r], * __restrict b = t[3 * r + 1], * __restrict e = t[3 * r + 2];
    float* __restrict u0 = u[4 * r], * __restrict u1 = u[4 * r + 1], * __restrict u2 = u[4 * r + 2], * __restrict u3 = u[4 * r + 3];
    for (int64_t i = 0; i < n; ++i) {
      u0[i] = a[i];
      u1[i] = 0.5f * (a[i] + b[i] + e[i]);
      u2[i] = 0.5f * (a[i] - b[i] + e[i]);
      u3[i] = e[i];
    }
  }
}

// G^T d down the columns of a 4 x 4 block of rows (d[4 r + col]) into t[4 r' + col] for r' < 3:
// (d0, d1, d2, d3) -> (d0 + (d1 + d2) / 2, (d1 - d2) / 2, (d1 + d2) / 2 + d3).
RAGRASP_AVX2 void gradient_columns(const float* const* d, int64_t n, float* const* t) {
  for (int col = 0; col < 4; ++col) {
    const float* __restrict d0 = d[col], * __restrict d1 = d[4 + col], * __restrict d2 = d[8 + col], * __restrict d3 = d[12 + col];
    float* __restrict t0 = t[col], * __restrict t1 = t[4 + col], * __restrict t2 = t[8 + col];
    for (int64_t i = 0; i < n; ++i) {
      t0[i] = d0[i] + 0.5f * (d1[i] + d2[i]);
      t1[i] = 0.5f * (d1[i] - d2[i]);
      t2[i] = 0.5f * (d1[i] + d2[i]) + d3[i];
    }
  }
}

// The same along the rows of t (3 rows of 4) into g[3 r + s].
RAGRASP_AVX2 void gradient_rows(const float* const* t, int64_t n, float* const* g) {
  for (int r = 0; r < 3; ++r) {
    const float* __restrict d0 = t[4 * r], * __restrict d1 = t[4 * r + 1], * __restrict d2 = t[4 * r + 2], * __restrict d3 = t[4 * r + 3];
    float* __restrict g0 = g[3 * r], * __restrict g1 = g[3 * r + 1], * __restrict g2 = g[3 * r + 2];
    for (int64_t i = 0; i < n; ++i) {
      g0[i] = d0[i] + 0.5f * (d1[i] + d2[i]);
      g1[i] = 0.5f * (d1[i] - d2[i]);
      g2[i] = 0.5f * (d1[i] + d2[i]) + d3[i];
    }
  }
}

// The transformed kernel u [16, C, O] of a weight [O, C, 3, 3]: u[xi][c][o] = (G w[o][c] G^T)[xi], computed on the
// weight laid out as [C, 3, 3, O] so that each step runs along the output channels.
torch::Tensor transformed_kernel(const torch::Tensor& weight) {
  const int64_t o = weight.size(0), c = weight.size(1);
  const torch::Tensor w = weight.permute({1, 2, 3, 0}).contiguous();
  torch::Tensor u = torch::empty({kPoints, c, o}, w.options());
  const float* src = w.data_ptr<float>();
  float* dst = u.data_ptr<float>();
  at::parallel_for(0, c, 8, [&](int64_t begin, int64_t end) {
    std::vector<float> scratch(12 * o);
    const float* k[9];
    float* t[12];
    float* out[kPoints];
    for (int i = 0; i < 12; ++i) t[i] = scratch.data() + i * o;
    for (int64_t ci = begin; ci < end; ++ci) {
      for (int i = 0; i < 9; ++i) k[i] = src + (ci * 9 + i) * o;
      for (int xi = 0; xi < kPoints; ++xi) out[xi] = dst + (xi * c + ci) * o;
      kernel_columns(k, o, t);
      kernel_rows(t, o, out);
    }
  });
  return u;
}

// The weight gradient, laid out as `weight`, from its transformed form du [16, C, O]: G^T du[.][c][o] G.
torch::Tensor weight_gradient(const torch::Tensor& du, const torch::Tensor& weight) {
  const int64_t o = weight.size(0), c = weight.size(1);
  torch::Tensor g = torch::empty({c, 3, 3, o}, du.options());
  const float* src = du.data_ptr<float>();
  float* dst = g.data_ptr<float>();
  at::parallel_for(0, c, 8, [&](int64_t begin, int64_t end) {
    std::vector<float> scratch(12 * o);
    const float* d[kPoints];
    float* t[12];
    float* out[9];
    for (int i = 0; i < 12; ++i) t[i] = scratch.data() + i * o;
    for (int64_t ci = begin; ci < end; ++ci) {
      for (int xi = 0; xi < kPoints; ++xi) d[xi] = src + (xi * c + ci) * o;
      for (int i = 0; i < 9; ++i) out[i] = dst + (ci * 9 + i) * o;
      gradient_columns(d, o, t);
      gradient_rows(t, o, out);
    }
  });
  torch::Tensor gw = torch::empty_like(weight);
  gw.copy_(g.permute({3, 0, 1, 2}));
  return gw;
}

// The point of the kernel turned by 180 degrees: G turns a reversed column (c, b, a) into (G (a, b, c)) with its
// first and last entries swapped, so xi = 4 r + s of the turned kernel's transform is (p(r), p(s)) of the kernel's,
// p swapping 0 and 3.
int64_t turned_point(int64_t xi) {
  const auto p = [](int64_t i) { return i == 0 ? 3 : i == 3 ? 0 : i; };
  return 4 * p(xi / 4) + p(xi % 4);
}

// out[xi] = a[xi] b[xi'] for the 16 points, b transposed when `transpose_b`, xi' = turned_point(xi) when `turned_b`;
// a transposed when `transpose_a`. The 16 products are split over the threads, each one BLAS call on one thread.
torch::Tensor products(const torch::Tensor& a, bool transpose_a, const torch::Tensor& b, bool transpose_b,
                       bool turned_b) {
  const int64_t rows = transpose_a ? a.size(2) : a.size(1), cols = transpose_b ? b.size(1) : b.size(2);
  torch::Tensor out = torch::empty({kPoints, rows, cols}, a.options());
  const bool inference = c10::InferenceMode::is_enabled();
  at::parallel_for(0, kPoints, 1, [&](int64_t begin, int64_t end) {
    // Inside the parallel region BLAS runs on this thread alone (OpenBLAS's OpenMP build checks for an enclosing
    // region); grad and inference mode are per thread.
    c10::InferenceMode inference_mode(inference);
    torch::NoGradGuard no_grad;
    for (int64_t k = begin; k < end; ++k) {
      const torch::Tensor ak = transpose_a ? a[k].t() : a[k];
      const torch::Tensor bk = turned_b ? b[turned_point(k)] : b[k];
      torch::Tensor ok = out[k];
      torch::mm_out(ok, ak, transpose_b ? bk.t() : bk);
    }
  });
  return out;
}

struct WinogradConvFunction : torch::autograd::Function<WinogradConvFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x,
                               const torch::Tensor& weight) {
    const torch::Tensor v = transformed_input(x);
    const torch::Tensor u = transformed_kernel(weight);
    ctx->save_for_backward({v, u, weight});
    return output_of(products(v, false, u, false, false), tiles_of(x));
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &v = saved[0], &u = saved[1], &weight = saved[2];
    const torch::Tensor go = grads[0].contiguous(torch::MemoryFormat::ChannelsLast);
    torch::Tensor gx, gw;
    if (ctx->needs_input_grad(0)) {
      // The input gradient: go convolved with the kernel turned by 180 degrees, in and out swapped, whose
      // transform at xi is u[turned_point(xi)] transposed.
      gx = output_of(products(transformed_input(go), false, u, true, true), tiles_of(go));
    }
    if (ctx->needs_input_grad(1))
      gw = weight_gradient(products(v, true, transformed_gradient(go), false, false), weight);
    return {gx, gw};
  }
};

std::atomic<WinogradUse> use_setting{WinogradUse::kWhereFaster};

bool allowed_here() {
  switch (use_setting.load()) {
    case WinogradUse::kWhereFaster: return cpu_has_avx2_fma() && !onednn_runs_avx512();
    case WinogradUse::kWhereverItRuns: return cpu_has_avx2_fma();
    case WinogradUse::kNever: return false;
  }
  return false;
}

}  // namespace

WinogradUse set_winograd_conv3x3_use(WinogradUse use) { return use_setting.exchange(use); }

bool winograd_conv3x3_applies(const torch::nn::Conv2dImpl& conv, const torch::Tensor& x) {
  const auto& o = conv.options;
  const auto* padding = c10::get_if<torch::ExpandingArray<2>>(&o.padding());
  const torch::Tensor& w = conv.weight;
  return allowed_here() && torch::GradMode::is_enabled() && (x.requires_grad() || w.requires_grad()) &&
         !torch::jit::tracer::isTracing() && !at::autocast::is_cpu_enabled() && x.dim() == 4 && x.device().is_cpu() &&
         x.layout() == torch::kStrided && x.scalar_type() == torch::kFloat &&
         x.is_contiguous(torch::MemoryFormat::ChannelsLast) && (*o.kernel_size())[0] == 3 &&
         (*o.kernel_size())[1] == 3 && (*o.stride())[0] == 1 && (*o.stride())[1] == 1 && padding &&
         (**padding)[0] == 1 && (**padding)[1] == 1 && (*o.dilation())[0] == 1 && (*o.dilation())[1] == 1 &&
         o.groups() == 1 && !o.bias() && c10::holds_alternative<torch::enumtype::kZeros>(o.padding_mode()) &&
         w.device().is_cpu() && w.scalar_type() == torch::kFloat && w.size(1) == x.size(1);
}

torch::Tensor winograd_conv3x3(const torch::Tensor& x, const torch::Tensor& weight) {
  TORCH_CHECK(x.dim() == 4 && x.scalar_type() == torch::kFloat && x.is_contiguous(torch::MemoryFormat::ChannelsLast),
              "winograd_conv3x3: the input must be a 4-d float32 channels-last tensor");
  TORCH_CHECK(weight.dim() == 4 && weight.size(1) == x.size(1) && weight.size(2) == 3 && weight.size(3) == 3 &&
                  weight.scalar_type() == torch::kFloat,
              "winograd_conv3x3: the weight must be float32 [out, ", x.size(1), ", 3, 3]");
  return WinogradConvFunction::apply(x, weight);
}

}  // namespace ragrasp::models
