#include "ragrasp/deploy/predictor.h"

#include <limits>

#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/device.h"

namespace ragrasp {

InferenceOptions Predictor::default_options() {
  InferenceOptions o;
  o.device = default_device();
  return o;
}

Predictor::Predictor(const Config& config, const std::string& weights, const InferenceOptions& options)
    : config_(config), anchors_(anchors_of_weights(config.model, weights)) {
  models::GraspNet net = build_model(config.model);
  weights_ = load_weights(net, weights, config.model.name);
  engine_ = std::make_unique<InferenceEngine>(config.model, net, anchors_, options);
}

ImageDetections Predictor::detect(const cv::Mat& bgr, const DetectOptions& options) {
  return detect(std::vector<cv::Mat>{bgr}, options).front();
}

std::vector<ImageDetections> Predictor::detect(const std::vector<cv::Mat>& bgr, const DetectOptions& options) {
  const ImageSize size = config_.model.input_size;
  std::vector<ImageDetections> out(bgr.size());
  std::vector<torch::Tensor> inputs;
  for (size_t i = 0; i < bgr.size(); ++i) {
    out[i].letterbox = letterbox_for(ImageSize{bgr[i].cols, bgr[i].rows}, size);
    inputs.push_back(image_to_tensor(letterbox_image(bgr[i], size)));
  }
  if (inputs.empty()) return out;
  const torch::Tensor decoded = engine_->decoded(torch::stack(inputs));
  NmsOptions nms = options.nms;
  if (!options.suppress) nms.iou = std::numeric_limits<double>::infinity();  // no IoU reaches it
  for (size_t i = 0; i < bgr.size(); ++i) {
    ImageDetections& image = out[i];
    // Candidates centred in the padding are dropped before NMS: they must neither suppress nor be counted.
    std::vector<ScoredGrasp> candidates;
    std::vector<Grasp> in_image;  // candidate k in the image's pixels
    for (const Detection& d : select_detections(decoded[static_cast<int64_t>(i)], 0, nms.min_confidence)) {
      const Grasp g = to_image_space(d.grasp, image.letterbox);
      if (g.cx >= 0 && g.cx <= bgr[i].cols && g.cy >= 0 && g.cy <= bgr[i].rows) {
        candidates.push_back({d.grasp, d.confidence});
        in_image.push_back(g);
      } else {
        ++image.outside_image;
      }
    }
    for (int k : rotated_nms(candidates, nms)) image.detections.push_back({candidates[k].confidence, in_image[k]});
  }
  return out;
}

}  // namespace ragrasp
