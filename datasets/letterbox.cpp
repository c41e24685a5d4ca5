#include "datasets/letterbox.h"

#include <algorithm>
#include <stdexcept>

namespace ragrasp {

Letterbox letterbox_for(ImageSize source, int input_size) {
  if (source.width <= 0 || source.height <= 0 || input_size <= 0)
    throw std::invalid_argument("letterbox: image and input sizes must be positive");
  Letterbox box;
  box.source = source;
  box.input_size = input_size;
  box.scale = static_cast<double>(input_size) / std::max(source.width, source.height);
  return box;
}

cv::Mat letterbox_image(const cv::Mat& image, int input_size, int interpolation) {
  if (image.empty()) throw std::invalid_argument("letterbox: empty image");
  const int side = std::max(image.cols, image.rows);
  cv::Mat square;
  cv::copyMakeBorder(image, square, 0, side - image.rows, 0, side - image.cols, cv::BORDER_CONSTANT,
                     cv::Scalar::all(0));
  if (side == input_size) return square;
  cv::Mat resized;
  cv::resize(square, resized, cv::Size(input_size, input_size), 0, 0, interpolation);
  return resized;
}

Grasp to_model_space(const Grasp& g, const Letterbox& box) {
  const double s = box.scale;
  return canonical(Grasp{g.cx * s, g.cy * s, g.w * s, g.h * s, g.theta});
}

Grasp to_image_space(const Grasp& g, const Letterbox& box) {
  const double s = 1.0 / box.scale;
  return Grasp{g.cx * s, g.cy * s, g.w * s, g.h * s, g.theta};
}

}  // namespace ragrasp
