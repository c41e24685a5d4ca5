#include "models/initialisation.h"

#include <cmath>

#include <torch/torch.h>

#include "models/batch_norm.h"
#include "models/inverted_residual.h"
#include "models/res_block.h"

namespace ragrasp::models {

namespace {

// The scale of the BatchNorm named `bn_weight` (a parameter path inside `block`).
void zero_scale(torch::nn::Module& block, const std::string& bn_weight) { block.named_parameters()[bn_weight].zero_(); }

double normal_cdf(double x) { return 0.5 * (1 + std::erf(x / std::sqrt(2.0))); }

// Sets an optional tensor (a bias, an affine parameter) and counts it.
int fill_if_defined(torch::Tensor& t, double value) {
  if (!t.defined()) return 0;
  t.fill_(value);
  return 1;
}

int initialise_as_authors(torch::nn::Module& net) {
  int set = 0;
  for (const auto& module : net.modules()) {
    if (auto* conv = module->as<torch::nn::Conv2dImpl>()) {
      torch::nn::init::kaiming_normal_(conv->weight, 0, torch::kFanOut);
      set += 1 + fill_if_defined(conv->bias, 0);
    } else if (auto* linear = module->as<torch::nn::LinearImpl>()) {
      truncated_normal_(linear->weight, 0, 0.02, -2, 2);
      set += 1 + fill_if_defined(linear->bias, 0);
    } else if (auto* norm = module->as<torch::nn::LayerNormImpl>()) {
      set += fill_if_defined(norm->weight, 1) + fill_if_defined(norm->bias, 0);
    } else if (auto* bn = module->as<SyncableBatchNorm2dImpl>()) {  // every block's BatchNorm (batch_norm.h)
      set += fill_if_defined(bn->weight, 1) + fill_if_defined(bn->bias, 0);
    }
  }
  return set;
}

int zero_residual_scales(torch::nn::Module& net) {
  int zeroed = 0;
  for (const auto& module : net.modules()) {
    if (module->as<ResBlockImpl>()) {
      zero_scale(*module, "res_conv_block.4.weight");
      ++zeroed;
    } else if (const auto* mv2 = module->as<InvertedResidualImpl>(); mv2 && mv2->has_residual()) {
      zero_scale(*module, "block.red_1x1.block.norm.weight");
      ++zeroed;
    }
  }
  return zeroed;
}

}  // namespace

void truncated_normal_(torch::Tensor& t, double mean, double std, double low, double high) {
  torch::NoGradGuard no_grad;
  const double lo = normal_cdf((low - mean) / std), hi = normal_cdf((high - mean) / std);
  t.uniform_(2 * lo - 1, 2 * hi - 1);
  t.erfinv_();
  t.mul_(std * std::sqrt(2.0)).add_(mean);
  t.clamp_(low, high);
}

int initialise(torch::nn::Module& net, Initialisation scheme) {
  torch::NoGradGuard no_grad;
  switch (scheme) {
    case Initialisation::kPytorch: return 0;
    case Initialisation::kAuthors: return initialise_as_authors(net);
    case Initialisation::kZeroResidual: return zero_residual_scales(net);
  }
  return 0;
}

}  // namespace ragrasp::models
