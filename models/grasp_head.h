#pragma once
// The interface of the three RA-GraspNet heads (RAGT, RAST, RARA): backbone features in, the raw
// anchor map [N, 6k, Hg, Wg] out (docs/method.md §3).
#include <torch/torch.h>

#include "models/feature_taps.h"
#include "models/mobilevit_backbone.h"

namespace ragrasp::models {

class GraspHeadImpl : public torch::nn::Module {
 public:
  // `taps`, when given, records the head's named points (models/feature_taps.h).
  virtual torch::Tensor forward(const BackboneFeatures& features, FeatureTaps* taps) = 0;
};

}  // namespace ragrasp::models
