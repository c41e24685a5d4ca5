#pragma once
// The docs/method.md §2 geometry: pad an image at the bottom (or right) with black to the model input's shape,
// then resize it to the model input with area interpolation. 640x480 at 416 x 416: 160 rows, factor 0.65; at
// 256 x 192 (the camera's shape): no padding, factor 0.4.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/label_io.h"
#include "ragrasp/core/grasp.h"
#include "ragrasp/core/image_size.h"

namespace ragrasp {

struct Letterbox {
  ImageSize source;    // the raw image
  ImageSize input;     // the model input
  double scale = 1.0;  // min(input width / width, input height / height)
};

Letterbox letterbox_for(ImageSize source, ImageSize input);

// Pads and resizes; interpolation defaults to area (the authors' choice); depth takes INTER_NEAREST_EXACT, which
// samples at pixel centres as the area resize does (prepare_sample).
cv::Mat letterbox_image(const cv::Mat& image, ImageSize input, int interpolation = cv::INTER_AREA);

// Raw-image pixels to model-input pixels: scales the centre and sides, then applies the h > w swap
// and wraps theta into [0, pi).
Grasp to_model_space(const Grasp& g, const Letterbox& box);
// Model-input pixels back to raw-image pixels (no swap: w stays the opening).
Grasp to_image_space(const Grasp& g, const Letterbox& box);

}  // namespace ragrasp
