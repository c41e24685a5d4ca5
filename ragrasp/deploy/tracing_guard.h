#pragma once
// Puts a model in the state the tracer needs and back again: eval mode, and no parameter requiring grad
// (the tracer refuses such tensors as graph constants; nothing traced here needs gradients). The destructor
// restores both, also when tracing throws.
#include <torch/torch.h>

#include <utility>
#include <vector>

namespace ragrasp {

class TracingGuard {
 public:
  explicit TracingGuard(torch::nn::Module& net) : net_(net), was_training_(net.is_training()) {
    net_.eval();
    for (auto& p : net_.parameters()) {
      grad_flags_.emplace_back(p, p.requires_grad());
      p.requires_grad_(false);
    }
  }
  ~TracingGuard() {
    net_.train(was_training_);
    for (auto& [p, flag] : grad_flags_) p.requires_grad_(flag);
  }
  TracingGuard(const TracingGuard&) = delete;
  TracingGuard& operator=(const TracingGuard&) = delete;

 private:
  torch::nn::Module& net_;
  bool was_training_;
  std::vector<std::pair<torch::Tensor, bool>> grad_flags_;
};

}  // namespace ragrasp
