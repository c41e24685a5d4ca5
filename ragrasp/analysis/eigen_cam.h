#pragma once
// Eigen-CAM (Muhammad and Yeasin, 2020): where a layer looks, as the projection of its activation onto
// the activation's first principal direction, without gradients or class scores.
#include <torch/torch.h>

#include <opencv2/core.hpp>

namespace ragrasp {

// activation [C, H, W] -> heatmap [H, W] (float, CPU) in [0, 1]: the activation as X [HW, C], X v1 with v1
// its first right singular vector, the sign of v1 chosen so that the map sums positive, ReLU, min-max
// normalised. A map that is constant after the ReLU (e.g. all zero) gives zeros.
torch::Tensor eigen_cam(const torch::Tensor& activation);

// The heatmap of a model input onto the image that was letterboxed into it (datasets/letterbox.h: the image
// fills the top-left of the padded canvas of the input's shape): resized bilinearly, JET-coloured, blended with the
// image at `alpha`. The result has the image's size.
cv::Mat overlay_heatmap(const cv::Mat& bgr, const torch::Tensor& heatmap, double alpha = 0.5);

}  // namespace ragrasp
