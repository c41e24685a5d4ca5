#pragma once
// What `ragrasp info` reports about a model: parameter counts and multiply-accumulates.
#include <cstdint>
#include <string>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"

namespace ragrasp {

// Multiply-accumulates of one forward pass, by kind of operator. `counted()` follows the convention of
// the `thop` profiler behind the paper's Table 2: convolutions and nn.Linear layers; the attention
// products (query x key, weights x value) are reported apart.
struct MacCount {
  int64_t conv = 0, linear = 0, attention = 0;
  int64_t counted() const { return conv + linear; }
};

struct ModelInfo {
  std::string model;
  int64_t parameters = 0;       // every registered parameter, as PyTorch counts them
  int64_t parameters_used = 0;  // without the unused template layers of the global transformers
  MacCount macs;
  ImageSize grid;  // grid cells across and down
  int anchors = 0;
  ImageSize input_size;
};

// Counts by tracing one forward pass on a 1 x 3 x H x W input in eval mode.
MacCount count_macs(models::GraspNet& net, ImageSize input_size);
ModelInfo describe_model(const ModelConfig& config, models::GraspNet& net);

}  // namespace ragrasp
