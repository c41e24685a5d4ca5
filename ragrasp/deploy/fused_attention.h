#pragma once
// Scaled dot-product attention as one operator for the CPU inference graph, and the graph pass that puts it
// in place of the traced softmax(q k^T) v.
//
// Traced, attention is two aten::bmm and a softmax, which LibTorch runs as a serial loop of BLAS calls with the
// scores going to memory and back between them; ragrasp::attention is models::sliced_attention
// (models/attention.h), the (sequence, head) slices on torch's threads: the same operations, the same results
// to float rounding.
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
