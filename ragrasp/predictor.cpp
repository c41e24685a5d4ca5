#include "ragrasp/predictor.h"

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

Predictor::Predictor(const Config& config, const std::string& weights)
    : config_(config), anchors_(anchor_config_of(config.model)), net_(build_model(config.model)) {
  weights_ = load_weights(net_, weights, config.model.name);
  if (torch::cuda::is_available()) device_ = torch::Device(torch::kCUDA);
  net_->to(device_);
  net_->eval();
}

torch::Tensor Predictor::raw(const torch::Tensor& images) {
  torch::InferenceMode guard;
  return net_->forward(images.to(device_));
}

ImageDetections Predictor::detect(const cv::Mat& bgr, int top_k, double threshold) {
  ImageDetections out;
  const int size = config_.model.input_size;
  out.letterbox = letterbox_for(ImageSize{bgr.cols, bgr.rows}, size);
  const auto input = image_to_tensor(letterbox_image(bgr, size)).unsqueeze(0).to(device_);
  torch::InferenceMode guard;
  out.detections = select_detections(decode(net_->forward(input), anchors_)[0], top_k, threshold);
  return out;
}

}  // namespace ragrasp
