#include "ragrasp/analysis/eigen_cam.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "datasets/letterbox.h"

namespace ragrasp {

torch::Tensor eigen_cam(const torch::Tensor& activation) {
  TORCH_CHECK(activation.dim() == 3, "Eigen-CAM takes one activation [C, H, W], got ", activation.sizes());
  const int64_t channels = activation.size(0), height = activation.size(1), width = activation.size(2);
  // Double precision: the SVD of a few hundred channels in float can lose the small differences of the map.
  const auto x = activation.detach().to(torch::kCPU, torch::kDouble).reshape({channels, height * width}).t();
  const auto vh = std::get<2>(torch::linalg_svd(x, /*full_matrices=*/false));
  auto map = torch::matmul(x, vh[0]);
  // The singular vector's sign is arbitrary: take the one under which the map is mostly positive.
  if (map.sum().item<double>() < 0) map = -map;
  map = torch::relu(map);
  const double lo = map.min().item<double>(), hi = map.max().item<double>();
  map = hi > lo ? (map - lo) / (hi - lo) : torch::zeros_like(map);
  return map.reshape({height, width}).to(torch::kFloat);
}

cv::Mat overlay_heatmap(const cv::Mat& bgr, const torch::Tensor& heatmap, double alpha) {
  TORCH_CHECK(heatmap.dim() == 2, "a heatmap is [H, W], got ", heatmap.sizes());
  const auto map = heatmap.to(torch::kCPU, torch::kFloat).contiguous();
  const cv::Mat small(static_cast<int>(map.size(0)), static_cast<int>(map.size(1)), CV_32F, map.data_ptr<float>());
  // The map covers the letterbox's canvas: the image padded at the bottom or right to the map's shape.
  const double scale = letterbox_for({bgr.cols, bgr.rows}, {small.cols, small.rows}).scale;
  const cv::Size canvas(std::max(bgr.cols, static_cast<int>(std::lround(small.cols / scale))),
                        std::max(bgr.rows, static_cast<int>(std::lround(small.rows / scale))));
  cv::Mat padded, levels, colours, out;
  cv::resize(small, padded, canvas, 0, 0, cv::INTER_LINEAR);
  padded(cv::Rect(0, 0, bgr.cols, bgr.rows)).convertTo(levels, CV_8U, 255.0);
  cv::applyColorMap(levels, colours, cv::COLORMAP_JET);
  cv::addWeighted(bgr, 1.0 - alpha, colours, alpha, 0.0, out);
  return out;
}

}  // namespace ragrasp
