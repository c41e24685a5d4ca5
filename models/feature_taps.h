#pragma once
// Named intermediate tensors of a GraspNet forward pass, recorded on request. LibTorch has no forward
// hooks, so the forward passes take an optional FeatureTaps*; given none they record nothing, and each
// point costs one pointer test. The points, in forward order:
//   backbone.conv_1, backbone.layer_1 ... backbone.layer_5 (layer_3..5: the features at strides 8, 16, 32)
//   RAGT: head.convset1 (RAGT-3 only), head.convset2, head.transformer_encoder
//   RAST: head.convset, head.semi_transformer.0, head.semi_transformer.1
//   RARA: head.convset, head.region_attention (the attention map), head.res_sppf
//   every head: head.detector.conv_input, the input of the Detector's last (1x1) conv
#include <torch/torch.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

namespace ragrasp::models {

class FeatureTaps {
 public:
  // Records the named points only; with no names, every point.
  explicit FeatureTaps(std::vector<std::string> wanted = {}) : wanted_(std::move(wanted)) {}

  void record(const std::string& name, const torch::Tensor& value) {
    if (wanted_.empty() || std::find(wanted_.begin(), wanted_.end(), name) != wanted_.end())
      recorded_.emplace_back(name, value);
  }

  const std::vector<std::pair<std::string, torch::Tensor>>& recorded() const { return recorded_; }

 private:
  std::vector<std::string> wanted_;
  std::vector<std::pair<std::string, torch::Tensor>> recorded_;
};

inline void tap(FeatureTaps* taps, const char* name, const torch::Tensor& value) {
  if (taps) taps->record(name, value);
}

}  // namespace ragrasp::models
