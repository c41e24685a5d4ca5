#pragma once
// A model run for analysis (explain, similarity): the activation of one named point of the forward pass
// (models/feature_taps.h) for an image, together with the grasps that the same pass detects.
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "ragrasp/deploy/predictor.h"
#include "ragrasp/io/weights.h"

namespace ragrasp {

struct LayerActivation {
  torch::Tensor activation;  // [C, H, W], float, on the CPU
  ImageDetections detections;
};

class LayerProbe {
 public:
  // Builds the config's model and loads `weights` as Predictor does (its anchors from ragrasp/io/checkpoint.h:
  // anchors_of_weights), on `device`; an empty `weights` keeps the random initial weights, which is enough to
  // list the layers.
  LayerProbe(const Config& config, const std::string& weights, const torch::Device& device = torch::kCPU);

  // Every named point with its shape [C, H, W] at the config's input size, in forward order.
  std::vector<std::pair<std::string, std::vector<int64_t>>> layers();

  // Letterboxes the image into the model and runs it once. Throws std::invalid_argument listing the
  // layers when `layer` is none of them.
  LayerActivation run(const cv::Mat& bgr, const std::string& layer, int top_k = 1);

  const LoadSummary& weights() const { return weights_; }

 private:
  Config config_;
  AnchorConfig anchors_;
  models::GraspNet net_{nullptr};
  LoadSummary weights_;
  torch::Device device_;
};

}  // namespace ragrasp
