#include "models/initialisation.h"

#include "models/inverted_residual.h"
#include "models/res_block.h"

namespace ragrasp::models {

namespace {

// The scale of the BatchNorm named `bn_weight` (a parameter path inside `block`).
void zero_scale(torch::nn::Module& block, const std::string& bn_weight) {
  torch::NoGradGuard no_grad;
  block.named_parameters()[bn_weight].zero_();
}

}  // namespace

int initialise(torch::nn::Module& net, Initialisation scheme) {
  if (scheme == Initialisation::kPytorch) return 0;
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

}  // namespace ragrasp::models
