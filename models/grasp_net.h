#pragma once
// An RA-GraspNet: the MobileViT-S backbone and one head. forward() returns the raw anchor map
// [N, 6k, Hg, Wg]; channel a*6 + f holds field f (confidence, tx, ty, tw, th, ttheta) of anchor a.
#include <memory>

#include "models/grasp_head.h"
#include "models/mobilevit_backbone.h"

namespace ragrasp::models {

class GraspNetImpl : public torch::nn::Module {
 public:
  GraspNetImpl(MobileViTBackbone backbone, std::shared_ptr<GraspHeadImpl> head);
  // `taps`, when given, records the named points of models/feature_taps.h; the output is the same.
  torch::Tensor forward(const torch::Tensor& images, FeatureTaps* taps = nullptr);

  MobileViTBackbone backbone() const { return backbone_; }
  GraspHeadImpl& head() const { return *head_; }

 private:
  MobileViTBackbone backbone_{nullptr};
  std::shared_ptr<GraspHeadImpl> head_;
};
TORCH_MODULE(GraspNet);

}  // namespace ragrasp::models
