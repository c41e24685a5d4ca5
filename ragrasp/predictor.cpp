#include "ragrasp/predictor.h"

#include "ragrasp/checkpoint.h"
#include "ragrasp/image_tensor.h"
#include "ragrasp/registry.h"

namespace ragrasp {

AnchorConfig anchor_config_of(const ModelConfig& model) {
  AnchorConfig a;
  a.anchors = model.anchors;
  a.anchor_w = model.anchor_w;
  a.anchor_h = model.anchor_h;
  a.stride = stride_of(model.architecture);
  a.input_size = model.input_size;
  return a;
}

AnchorConfig anchor_config_of_weights(const ModelConfig& model, const std::string& weights) {
  AnchorConfig a = anchor_config_of(model);
  if (!weights.empty() && is_ragrasp_checkpoint(weights)) {
    const CheckpointMeta meta = read_checkpoint_meta(weights);
    if (meta.anchor_w > 0 && meta.anchor_h > 0) a.anchor_w = meta.anchor_w, a.anchor_h = meta.anchor_h;
  }
  return a;
}

InferenceOptions Predictor::default_options() {
  InferenceOptions o;
  o.device = default_inference_device();
  return o;
}

Predictor::Predictor(const Config& config, const std::string& weights, const InferenceOptions& options)
    : config_(config), anchors_(anchor_config_of_weights(config.model, weights)) {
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
  out.detections = select_detections(engine_->decoded(input)[0], top_k, threshold);
  return out;
}

}  // namespace ragrasp
