#pragma once
// An untrained net for the inference tests: built with torch's generator seeded with `seed`, its BatchNorm
// statistics randomised too (ragrasp/deploy/batchnorm_folding.h), so that folding does real work; eval mode.
#include <cstdint>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"
#include "ragrasp/deploy/batchnorm_folding.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp::test {

inline models::GraspNet random_net(const ModelConfig& config, std::uint64_t seed = 1) {
  torch::manual_seed(seed);
  models::GraspNet net = build_model(config);
  randomize_batchnorms(*net, seed + 100);
  net->eval();
  return net;
}

}  // namespace ragrasp::test
