#include "models/grasp_net.h"

namespace ragrasp::models {

GraspNetImpl::GraspNetImpl(MobileViTBackbone backbone, std::shared_ptr<GraspHeadImpl> head)
    : backbone_(register_module("backbone", std::move(backbone))), head_(register_module("head", std::move(head))) {}

torch::Tensor GraspNetImpl::forward(const torch::Tensor& images, FeatureTaps* taps) {
  return head_->forward(backbone_->forward(images, taps), taps);
}

}  // namespace ragrasp::models
