#pragma once
// Multi-head scaled dot-product attention over a fused projection, shared by the MobileViT block's patch
// attention (ml-cvnets) and the global transformer (PyTorch's nn.MultiheadAttention): both lay the fused
// projection out as [q | k | v], each split into heads in order.
#include <torch/torch.h>

namespace ragrasp::models {

// qkv: [B, N, 3d] -> [B, N, d] (before the output projection). Dropout on the attention weights in training.
torch::Tensor fused_attention(const torch::Tensor& qkv, int64_t heads, double dropout = 0.0, bool training = false);

}  // namespace ragrasp::models
