#include "models/attention.h"

#include <torch/csrc/jit/frontend/tracer.h>

#include <cmath>

namespace ragrasp::models {

namespace {

// Below this many tokens a slice is too small to pay for its own calls, and LibTorch's batched products win
// (MobileViT's stride-32 block at 256 x 192 px has 12).
constexpr int64_t kSlicedFromTokens = 32;

// Matrix i of t [..., N, d], any strides, the leading positions counted last-fastest.
torch::Tensor matrix(const torch::Tensor& t, int64_t i) {
  int64_t offset = t.storage_offset();
  for (int64_t d = t.dim() - 3; d >= 0; --d) {
    offset += (i % t.size(d)) * t.stride(d);
    i /= t.size(d);
  }
  return t.as_strided({t.size(-2), t.size(-1)}, {t.stride(-2), t.stride(-1)}, offset);
}

// 1 / sqrt(head size): the scale of the scores.
double score_scale(const torch::Tensor& qkv, int64_t heads) {
  return 1.0 / std::sqrt(static_cast<double>(qkv.size(2) / 3 / heads));
}

int64_t matrices(const torch::Tensor& t) {
  int64_t n = 1;
  for (int64_t d = 0; d + 2 < t.dim(); ++d) n *= t.size(d);
  return n;
}

// out_i = softmax(scale * q_i k_i^T) v_i for every slice i; probs (when given, [S, Nq, Nk]) keeps the softmax.
void attend(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, double scale,
            const torch::Tensor& out, const torch::Tensor* probs) {
  const int64_t nq = q.size(-2), nk = k.size(-2);
  const bool inference = c10::InferenceMode::is_enabled();
  at::parallel_for(0, matrices(q), 1, [&](int64_t begin, int64_t end) {
    // Inside the parallel region BLAS and softmax run on this thread alone (OpenBLAS's OpenMP build and ATen
    // both check for an enclosing region). Grad and inference mode are per thread: set here as on the caller's
    // (an inference tensor is written only in inference mode).
    c10::InferenceMode inference_mode(inference);
    torch::NoGradGuard no_grad;
    torch::Tensor scores = torch::empty({nq, nk}, q.options());
    torch::Tensor own = probs ? torch::Tensor() : torch::empty({nq, nk}, q.options());
    for (int64_t i = begin; i < end; ++i) {
      torch::addmm_out(scores, scores, matrix(q, i), matrix(k, i).t(), 0.0, scale);
      torch::Tensor p = probs ? (*probs)[i] : own;
      torch::_softmax_out(p, scores, 1, false);
      torch::Tensor o = matrix(out, i);
      torch::mm_out(o, p, matrix(v, i));
    }
  });
}

// [B, N, 3d] as the [B, heads, N, hd] views of its q, k and v.
struct HeadViews {
  torch::Tensor q, k, v;
};

HeadViews head_views(const torch::Tensor& qkv, int64_t heads) {
  const int64_t tokens = qkv.size(1), dim = qkv.size(2) / 3;
  const torch::Tensor split = qkv.reshape({qkv.size(0), tokens, 3, heads, dim / heads}).permute({2, 0, 3, 1, 4});
  return {split[0], split[1], split[2]};
}

// [B, N, d] as [B, heads, N, hd].
torch::Tensor heads_of(const torch::Tensor& t, int64_t heads) {
  return t.view({t.size(0), t.size(1), heads, t.size(2) / heads}).permute({0, 2, 1, 3});
}

// The attention of a fused projection [B, N, 3d] -> [B, N, d], its softmax kept in probs when given.
torch::Tensor attend_fused(const torch::Tensor& qkv, int64_t heads, const torch::Tensor* probs) {
  const HeadViews x = head_views(qkv, heads);
  torch::Tensor out = torch::empty({qkv.size(0), qkv.size(1), qkv.size(2) / 3}, qkv.options());
  attend(x.q, x.k, x.v, score_scale(qkv, heads), heads_of(out, heads), probs);
  return out;
}

// The sliced attention of a fused projection as one autograd function. Backward per slice, with P the saved
// softmax and s the scale: dv = P^T do; dS = s P * (do v^T - rowsum(P * do v^T)); dq = dS k; dk = dS^T q.
struct SlicedAttentionFunction : torch::autograd::Function<SlicedAttentionFunction> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& qkv_in, int64_t heads) {
    const torch::Tensor qkv = qkv_in.contiguous();
    const int64_t tokens = qkv.size(1);
    const torch::Tensor probs = torch::empty({qkv.size(0) * heads, tokens, tokens}, qkv.options());
    torch::Tensor out = attend_fused(qkv, heads, &probs);
    ctx->save_for_backward({qkv, probs});
    ctx->saved_data["heads"] = heads;
    return out;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &qkv = saved[0], &probs = saved[1];
    const int64_t heads = ctx->saved_data["heads"].toInt();
    const int64_t tokens = qkv.size(1);
    const float scale = static_cast<float>(score_scale(qkv, heads));
    const HeadViews x = head_views(qkv, heads);
    const torch::Tensor go = heads_of(grads[0].contiguous(), heads);
    torch::Tensor grad = torch::empty_like(qkv);
    const HeadViews g = head_views(grad, heads);
    at::parallel_for(0, matrices(x.q), 1, [&](int64_t begin, int64_t end) {
      torch::NoGradGuard no_grad;
      torch::Tensor ds = torch::empty({tokens, tokens}, qkv.options());
      for (int64_t i = begin; i < end; ++i) {
        const torch::Tensor p = probs[i], gi = matrix(go, i);
        torch::Tensor gv = matrix(g.v, i), gq = matrix(g.q, i), gk = matrix(g.k, i);
        torch::mm_out(gv, p.t(), gi);
        torch::mm_out(ds, gi, matrix(x.v, i).t());
        const float* pr = p.data_ptr<float>();
        float* d = ds.data_ptr<float>();
        for (int64_t r = 0; r < tokens; ++r, pr += tokens, d += tokens) {
          // Eight partial sums, so that the compiler can keep them in one vector register.
          float part[8] = {};
          int64_t c = 0;
          for (; c + 8 <= tokens; c += 8)
            for (int l = 0; l < 8; ++l) part[l] += d[c + l] * pr[c + l];
          float dot = 0;
          for (; c < tokens; ++c) dot += d[c] * pr[c];
          for (int l = 0; l < 8; ++l) dot += part[l];
          for (c = 0; c < tokens; ++c) d[c] = (d[c] - dot) * pr[c] * scale;
        }
        torch::mm_out(gq, ds, matrix(x.k, i));
        torch::mm_out(gk, ds.t(), matrix(x.q, i));
      }
    });
    return {grad, torch::Tensor()};
  }
};

bool sliced_applies(const torch::Tensor& qkv) {
  return qkv.device().is_cpu() && qkv.layout() == torch::kStrided && qkv.scalar_type() == torch::kFloat &&
         qkv.dim() == 3 && qkv.size(0) > 0 && qkv.size(1) >= kSlicedFromTokens && !torch::jit::tracer::isTracing();
}

}  // namespace

torch::Tensor sliced_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v, double scale) {
  std::vector<int64_t> sizes(q.sizes().begin(), q.sizes().end() - 1);
  sizes.push_back(v.size(-1));
  torch::Tensor out = torch::empty(sizes, q.options());
  attend(q, k, v, scale, out, nullptr);
  return out;
}

torch::Tensor fused_attention(const torch::Tensor& qkv, int64_t heads, double dropout, bool training) {
  if (sliced_applies(qkv) && !(training && dropout > 0)) {
    if (torch::GradMode::is_enabled() && qkv.requires_grad()) return SlicedAttentionFunction::apply(qkv, heads);
    return attend_fused(qkv, heads, nullptr);
  }
  // The batch stays -1 so that a traced graph (ragrasp export) takes any batch size.
  const int64_t tokens = qkv.size(1), dim = qkv.size(2) / 3;
  const int64_t head_dim = dim / heads;
  // [B, N, 3, heads, hd] -> [3, B, heads, N, hd]
  auto split = qkv.reshape({-1, tokens, 3, heads, head_dim}).permute({2, 0, 3, 1, 4});
  auto query = split[0] * score_scale(qkv, heads);
  auto weights = torch::softmax(torch::matmul(query, split[1].transpose(-1, -2)), -1);
  if (training && dropout > 0) weights = torch::dropout(weights, dropout, true);
  return torch::matmul(weights, split[2]).transpose(1, 2).reshape({-1, tokens, dim});
}

}  // namespace ragrasp::models
