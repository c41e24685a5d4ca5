#pragma once
// Images into the network's input format (docs/method.md §2): RGB, float in [0, 1], no mean/std
// normalisation, channels first.
#include <torch/torch.h>
#include <opencv2/core.hpp>

namespace ragrasp {

// An 8-bit BGR image (OpenCV's order) to a new [3, H, W] float tensor.
torch::Tensor image_to_tensor(const cv::Mat& bgr);

// The same into `out`, a contiguous float [3, H, W] tensor, without torch operations, so that data worker
// threads never start OpenMP teams of their own.
void write_image_tensor(const cv::Mat& bgr, torch::Tensor out);

}  // namespace ragrasp
