#pragma once
// Images in and out of the network's input format (SPEC section 2): RGB, float in [0, 1], no mean/std
// normalisation, NCHW.
#include <opencv2/core.hpp>
#include <torch/torch.h>

namespace ragrasp {

// An 8-bit BGR image (OpenCV's order) to a [3, H, W] float tensor.
torch::Tensor image_to_tensor(const cv::Mat& bgr);

// Reads an image file; throws std::runtime_error naming the file when it cannot be decoded.
cv::Mat read_image(const std::string& path);

}  // namespace ragrasp
