#include "ragrasp/deploy/batchnorm_folding.h"

#include <fmt/format.h>

#include <stdexcept>
#include <string>

#include "models/batch_norm.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp {

namespace {

// register_parameter refuses a name already taken, and a bias-free Conv2d has registered "bias" (undefined):
// the folded bias replaces the entry of the module's parameter table, which a derived type may name.
struct ParameterTable : torch::nn::Module {
  static torch::Tensor& entry(torch::nn::Module& m, const std::string& name) {
    return (m.*&ParameterTable::parameters_)[name];
  }
};

// Folds `bn` into `conv` (eval-mode statistics), in double precision.
void fold_into(torch::nn::Conv2dImpl& conv, const models::SyncableBatchNorm2dImpl& bn) {
  torch::NoGradGuard no_grad;
  const auto dtype = conv.weight.scalar_type();
  const auto var = bn.running_var.to(torch::kDouble), mean = bn.running_mean.to(torch::kDouble);
  auto gamma = torch::ones_like(var), beta = torch::zeros_like(var);
  if (bn.options.affine()) gamma = bn.weight.to(torch::kDouble), beta = bn.bias.to(torch::kDouble);
  const auto scale = gamma / torch::sqrt(var + bn.options.eps());
  const auto bias = conv.bias.defined() ? conv.bias.to(torch::kDouble) : torch::zeros_like(mean);
  const auto weight = conv.weight.to(torch::kDouble) * scale.reshape({-1, 1, 1, 1});
  conv.weight.set_data(weight.to(dtype).contiguous());
  // Registered, so that to(), clone and named_parameters() see it; forward() reads the member.
  torch::Tensor& registered = ParameterTable::entry(conv, "bias");
  registered = ((bias - mean) * scale + beta).to(dtype);
  registered.set_requires_grad(conv.weight.requires_grad());
  conv.bias = registered;
  conv.options.bias(true);
}

// Returns how many BatchNorms it folded.
int fold_sequential(torch::nn::SequentialImpl& seq) {
  int folded = 0;
  const auto children = seq.named_children();  // registration order = forward order
  auto it = seq.begin();
  torch::nn::Conv2dImpl* previous_conv = nullptr;
  for (std::size_t i = 0; i < children.size() && it != seq.end(); ++i, ++it) {
    const std::shared_ptr<torch::nn::Module>& child = children[i].value();
    if (auto* bn = dynamic_cast<models::SyncableBatchNorm2dImpl*>(child.get())) {
      if (previous_conv != nullptr && bn->options.track_running_stats()) {
        fold_into(*previous_conv, *bn);
        torch::nn::Identity identity;
        seq.replace_module(children[i].key(), identity);
        *it = torch::nn::AnyModule(identity);
        ++folded;
      }
      previous_conv = nullptr;
      continue;
    }
    previous_conv = dynamic_cast<torch::nn::Conv2dImpl*>(child.get());
  }
  return folded;
}

}  // namespace

FoldSummary fold_batchnorms(torch::nn::Module& module) {
  FoldSummary summary;
  std::vector<torch::nn::SequentialImpl*> sequentials;
  int batchnorms = 0;
  for (const auto& m : module.modules(/*include_self=*/true)) {
    if (auto* seq = dynamic_cast<torch::nn::SequentialImpl*>(m.get())) sequentials.push_back(seq);
    if (dynamic_cast<models::SyncableBatchNorm2dImpl*>(m.get())) ++batchnorms;
  }
  for (auto* seq : sequentials) summary.folded += fold_sequential(*seq);
  summary.kept = batchnorms - summary.folded;
  return summary;
}

void randomize_batchnorms(torch::nn::Module& module, std::uint64_t seed) {
  torch::NoGradGuard no_grad;
  torch::manual_seed(seed);
  for (const auto& m : module.modules(/*include_self=*/true)) {
    auto* bn = dynamic_cast<models::SyncableBatchNorm2dImpl*>(m.get());
    if (bn == nullptr) continue;
    const auto n = bn->running_mean.size(0);
    const auto uniform = [&](double lo, double hi) { return torch::rand({n}) * (hi - lo) + lo; };
    if (bn->options.affine()) {
      bn->weight.copy_(uniform(0.5, 1.5));
      bn->bias.copy_(uniform(-0.2, 0.2));
    }
    bn->running_mean.copy_(uniform(-0.2, 0.2));
    bn->running_var.copy_(uniform(0.5, 2.0));
  }
}

models::GraspNet folded_copy(const ModelConfig& config, models::GraspNet& net, FoldSummary* summary) {
  models::GraspNet copy = clone_model(config, net);
  const FoldSummary s = fold_batchnorms(*copy);
  if (summary) *summary = s;
  return copy;
}

}  // namespace ragrasp
