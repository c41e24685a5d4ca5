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

torch::Tensor Predictor::raw(const torch::Tensor& images) { return engine_->raw(images); }

ImageDetections Predictor::detect(const cv::Mat& bgr, int top_k, double threshold) {
  ImageDetections out;
  const int size = config_.model.input_size;
  out.letterbox = letterbox_for(ImageSize{bgr.cols, bgr.rows}, size);
  const auto input = image_to_tensor(letterbox_image(bgr, size)).unsqueeze(0);
  // Every candidate, most confident first; those centred in the padding are skipped, not counted in top_k.
  const std::vector<Detection> ranked = select_detections(
      engine_->decoded(input)[0], 0, top_k > 0 ? -std::numeric_limits<double>::infinity() : threshold);
  for (const Detection& d : ranked) {
    if (top_k > 0 && static_cast<int>(out.detections.size()) >= top_k) break;
    const Grasp g = to_image_space(d.grasp, out.letterbox);
    if (g.cx >= 0 && g.cx <= bgr.cols && g.cy >= 0 && g.cy <= bgr.rows)
      out.detections.push_back(d);
    else
      ++out.outside_image;
  }
  return out;
}

}  // namespace ragrasp
