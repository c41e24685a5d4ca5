#pragma once
// Multi-head scaled dot-product attention over a fused projection, shared by the MobileViT block's patch
// attention (ml-cvnets) and the global transformer (PyTorch's nn.MultiheadAttention): both lay the fused
// projection out as [q | k | v], each split into heads in order.
//
// On float32 CPU tensors the attention runs one (sequence, head) slice at a time on torch's threads, forward and
// backward. Why: without MKL, LibTorch's bmm is a serial loop of one BLAS call per slice, and at MobileViT's
// stride 8 ([192 x 36] x [36 x 192] at 256 x 192 px) those calls neither scale to two threads inside BLAS nor
// keep the [N, N] scores in cache between the products and the softmax. Here each slice is one thread's, with
// single-threaded BLAS, from the first product through the softmax to the second (and back): the same
// operations, the same results to float rounding, and the same results whatever the thread count.
#include <torch/torch.h>

namespace ragrasp::models {

// qkv: [B, N, 3d] -> [B, N, d] (before the output projection). Dropout on the attention weights in training.
torch::Tensor fused_attention(const torch::Tensor& qkv, int64_t heads, double dropout = 0.0, bool training = false);

// softmax(scale * q k^T, -1) v for q [..., Nq, d], k [..., Nk, d], v [..., Nk, dv] of the same leading sizes, any
// strides, float32 on the CPU, one slice per thread at a time (no autograd). Returns [..., Nq, dv], contiguous.
torch::Tensor sliced_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                               double scale = 1.0);

}  // namespace ragrasp::models
