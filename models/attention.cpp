#include "models/attention.h"

#include <cmath>

namespace ragrasp::models {

torch::Tensor fused_attention(const torch::Tensor& qkv, int64_t heads, double dropout, bool training) {
  // The batch stays -1 so that a traced graph (ragrasp export) takes any batch size.
  const int64_t tokens = qkv.size(1), dim = qkv.size(2) / 3;
  const int64_t head_dim = dim / heads;
  // [B, N, 3, heads, hd] -> [3, B, heads, N, hd]
  auto split = qkv.reshape({-1, tokens, 3, heads, head_dim}).permute({2, 0, 3, 1, 4});
  auto query = split[0] * (1.0 / std::sqrt(static_cast<double>(head_dim)));
  auto weights = torch::softmax(torch::matmul(query, split[1].transpose(-1, -2)), -1);
  if (training && dropout > 0) weights = torch::dropout(weights, dropout, true);
  return torch::matmul(weights, split[2]).transpose(1, 2).reshape({-1, tokens, dim});
}

}  // namespace ragrasp::models
