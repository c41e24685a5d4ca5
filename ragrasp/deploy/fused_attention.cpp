#include "ragrasp/deploy/fused_attention.h"

#include <torch/csrc/jit/ir/constants.h>
#include <torch/csrc/jit/passes/dead_code_elimination.h>

#include <vector>

#include "models/attention.h"

namespace ragrasp {

namespace {

torch::Tensor reference_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v) {
  return torch::matmul(torch::softmax(torch::matmul(q, k.transpose(-1, -2)), -1), v);
}

bool same_leading_sizes(const torch::Tensor& a, const torch::Tensor& b) {
  return a.dim() == b.dim() && a.sizes().slice(0, a.dim() - 2).equals(b.sizes().slice(0, b.dim() - 2));
}

// A constant int input equal to `want`.
bool is_dim(torch::jit::Value* v, int64_t want) {
  const auto c = torch::jit::toIValue(v);
  return c && c->isInt() && c->toInt() == want;
}

bool single_use(torch::jit::Value* v) { return v->uses().size() == 1; }

}  // namespace

torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v) {
  const bool fast = q.device().is_cpu() && q.layout() == torch::kStrided && k.layout() == torch::kStrided &&
                    v.layout() == torch::kStrided && q.scalar_type() == torch::kFloat &&
                    k.scalar_type() == torch::kFloat && v.scalar_type() == torch::kFloat && q.dim() >= 3 &&
                    same_leading_sizes(q, k) && same_leading_sizes(q, v) && q.size(-1) == k.size(-1) &&
                    k.size(-2) == v.size(-2) && q.numel() > 0 && k.numel() > 0 && v.numel() > 0;
  return fast ? models::sliced_attention(q, k, v) : reference_attention(q, k, v);
}

int fuse_attention(const std::shared_ptr<torch::jit::Graph>& graph) {
  static const auto kind = c10::Symbol::fromQualString("ragrasp_inference::attention");
  std::vector<torch::jit::Node*> outputs;
  for (torch::jit::Node* n : graph->nodes()) {
    if (n->kind() != torch::jit::aten::matmul) continue;
    torch::jit::Value* p = n->input(0);
    torch::jit::Node* softmax = p->node();
    if (softmax->kind() != torch::jit::aten::softmax || !single_use(p) || softmax->inputs().size() != 3) continue;
    if (!is_dim(softmax->input(1), -1) || !softmax->input(2)->type()->cast<c10::NoneType>()) continue;
    torch::jit::Value* s = softmax->input(0);
    torch::jit::Node* scores = s->node();
    if (scores->kind() != torch::jit::aten::matmul || !single_use(s)) continue;
    torch::jit::Value* kt = scores->input(1);
    torch::jit::Node* transpose = kt->node();
    if (transpose->kind() != torch::jit::aten::transpose || !single_use(kt)) continue;
    const bool last_two = (is_dim(transpose->input(1), -1) && is_dim(transpose->input(2), -2)) ||
                          (is_dim(transpose->input(1), -2) && is_dim(transpose->input(2), -1));
    if (!last_two) continue;
    outputs.push_back(n);
  }
  for (torch::jit::Node* n : outputs) {
    torch::jit::Node* scores = n->input(0)->node()->input(0)->node();
    torch::jit::Value* q = scores->input(0);
    torch::jit::Value* k = scores->input(1)->node()->input(0);
    torch::jit::Node* fused = graph->create(kind, {q, k, n->input(1)});
    fused->insertBefore(n);
    fused->output()->setType(n->output()->type());
    n->output()->replaceAllUsesWith(fused->output());
  }
  torch::jit::EliminateDeadCode(graph);
  return static_cast<int>(outputs.size());
}

TORCH_LIBRARY(ragrasp_inference, m) { m.def("attention(Tensor q, Tensor k, Tensor v) -> Tensor", &attention); }

}  // namespace ragrasp
