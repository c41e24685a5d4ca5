#pragma once
// Running a trained model on images of any size: the SPEC section 2 letterbox in, decoded grasps out.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/letterbox.h"
#include "models/grasp_net.h"
#include "ragrasp/anchor_coder.h"
#include "ragrasp/config.h"
#include "ragrasp/weights.h"

namespace ragrasp {

struct ImageDetections {
  Letterbox letterbox;                // how the image was mapped into the model's input
  std::vector<Detection> detections;  // model-input pixels, most confident first
};

class Predictor {
 public:
  // Builds the config's model, loads `weights` (any kind load_weights accepts) and moves it to the GPU
  // when LibTorch has CUDA and one is present.
  Predictor(const Config& config, const std::string& weights);

  ImageDetections detect(const cv::Mat& bgr, int top_k, double threshold);
  // The raw head output for a batch of model-ready images [N, 3, S, S].
  torch::Tensor raw(const torch::Tensor& images);

  const AnchorConfig& anchors() const { return anchors_; }
  const ModelConfig& model_config() const { return config_.model; }
  const LoadSummary& weights() const { return weights_; }

 private:
  Config config_;
  AnchorConfig anchors_;
  models::GraspNet net_{nullptr};
  LoadSummary weights_;
  torch::Device device_{torch::kCPU};
};

AnchorConfig anchor_config_of(const ModelConfig& model);

}  // namespace ragrasp
