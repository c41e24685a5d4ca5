#pragma once
// Running a trained model on images of any size: the letterbox of docs/method.md §2 in, decoded grasps out,
// through an InferenceEngine (by default the optimised TorchScript path, on the GPU when there is one).
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "datasets/letterbox.h"
#include "models/grasp_net.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/grasp_nms.h"
#include "ragrasp/deploy/inference_engine.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

struct DetectOptions {
  NmsOptions nms;        // min_confidence, max_grasps and, with `suppress`, the NMS thresholds
  bool suppress = true;  // false: the max_grasps most confident, however they overlap (the authors' top-k)
};

struct ImageDetections {
  Letterbox letterbox;                // how the image was mapped into the model's input
  std::vector<Detection> detections;  // the image's own pixels (letterbox undone), most confident first
  // Candidates left out because their centre falls outside the original image (in the letterbox's padding).
  int outside_image = 0;
};

class Predictor {
 public:
  // Builds the config's model, loads `weights` (any kind load_weights accepts) and prepares the engine.
  Predictor(const Config& config, const std::string& weights, const InferenceOptions& options = default_options());

  // The grasps of `options` among those centred inside the image: at least min_confidence confident, after
  // rotated NMS (in model-input pixels, where the model's boxes live), at most max_grasps.
  ImageDetections detect(const cv::Mat& bgr, const DetectOptions& options);
  // The same for several images of any sizes in one batch.
  std::vector<ImageDetections> detect(const std::vector<cv::Mat>& bgr, const DetectOptions& options);

  const AnchorConfig& anchors() const { return anchors_; }
  const ModelConfig& model_config() const { return config_.model; }
  const LoadSummary& weights() const { return weights_; }
  const InferenceEngine& engine() const { return *engine_; }

  // The optimised TorchScript path on default_device() (ragrasp/runtime/device.h).
  static InferenceOptions default_options();

 private:
  Config config_;
  AnchorConfig anchors_;
  LoadSummary weights_;
  std::unique_ptr<InferenceEngine> engine_;
};

}  // namespace ragrasp
