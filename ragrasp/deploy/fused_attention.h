#pragma once
// Scaled dot-product attention as one operator for the CPU inference graph, and the graph pass that puts it
// in place of the traced softmax(q k^T) v.
//
// Traced, attention is two aten::bmm and a softmax. Without MKL, LibTorch's bmm is a serial loop of one BLAS
// call per (sequence, head): at 416 px MobileViT's stride-8 block alone makes 2 x 16 calls per layer on
// [676 x 36] x [36 x 676] products, each a parallel region of its own, and a 29 MB score tensor goes to
// memory and back between them. These shapes do not scale to two threads inside BLAS, and under load every
// region waits for a descheduled thread. ragrasp::attention runs the (sequence, head) slices on torch's
// threads instead, one slice per thread at a time with single-threaded BLAS, its [Nq, Nk] scores kept in
// cache from the first product through the softmax to the second: the same operations, the same results to
// float rounding.
//
// The operator exists only in this process (registered by this file): the pass is applied to a loaded or
// freshly frozen graph at run time, never to an archive that is saved (ragrasp export writes plain aten ops).
#include <torch/csrc/jit/ir/ir.h>
#include <torch/torch.h>

namespace ragrasp {

// softmax(q k^T, -1) v for q [..., Nq, d], k [..., Nk, d], v [..., Nk, dv] (q already scaled).
torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v);

// Replaces every matmul(softmax(matmul(q, k.transpose(-1, -2)), -1), v) on float CPU tensors of `graph` by
// ragrasp::attention(q, k, v). Returns how many it replaced.
int fuse_attention(const std::shared_ptr<torch::jit::Graph>& graph);

}  // namespace ragrasp
