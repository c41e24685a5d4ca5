#include "ragrasp/analysis/layer_probe.h"

#include <fmt/format.h>

#include <stdexcept>

#include "datasets/letterbox.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp {

LayerProbe::LayerProbe(const Config& config, const std::string& weights, const torch::Device& device)
    : config_(config),
      anchors_(anchors_of_weights(config.model, weights)),
      net_(build_model(config.model)),
      device_(device) {
  if (!weights.empty()) weights_ = load_weights(net_, weights, config.model.name);
  net_->to(device_);
  net_->eval();
}

std::vector<std::pair<std::string, std::vector<int64_t>>> LayerProbe::layers() {
  const ImageSize size = config_.model.input_size;
  models::FeatureTaps taps;
  {
    torch::InferenceMode guard;
    net_->forward(torch::zeros({1, 3, size.height, size.width}, device_), &taps);
  }
  std::vector<std::pair<std::string, std::vector<int64_t>>> out;
  for (const auto& [name, value] : taps.recorded()) {
    const auto sizes = value.sizes();
    out.emplace_back(name, std::vector<int64_t>(sizes.begin() + 1, sizes.end()));
  }
  return out;
}

LayerActivation LayerProbe::run(const cv::Mat& bgr, const std::string& layer, int top_k) {
  LayerActivation out;
  const ImageSize size = config_.model.input_size;
  out.detections.letterbox = letterbox_for(ImageSize{bgr.cols, bgr.rows}, size);
  const auto input = image_to_tensor(letterbox_image(bgr, size)).unsqueeze(0).to(device_);
  models::FeatureTaps taps({layer});
  {
    torch::InferenceMode guard;
    const auto raw = net_->forward(input, &taps);
    out.detections.detections = select_detections(decode(raw, anchors_)[0], top_k);
  }
  if (taps.recorded().empty()) {
    std::string names;
    for (const auto& [name, shape] : layers()) names += (names.empty() ? "" : ", ") + name;
    throw std::invalid_argument(fmt::format("{}: no layer {} (layers: {})", config_.model.name, layer, names));
  }
  // Out of inference mode: the caller may compute with it (e.g. the SVD of Eigen-CAM).
  out.activation = taps.recorded().front().second[0].to(torch::kCPU, torch::kFloat).clone();
  return out;
}

}  // namespace ragrasp
