#include "datasets/letterbox.h"

#include <algorithm>
#include <numeric>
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
  if (input_size <= 0) throw std::invalid_argument("letterbox: the input size must be positive");
  const int side = std::max(image.cols, image.rows), short_side = std::min(image.cols, image.rows);
  const bool wide = image.cols >= image.rows;  // padded at the bottom (else at the right)
  // The square's padding is black, and so is the output beyond what the image reaches. Padding only as far
  // as those output rows need, in a whole number of output rows (`step` of them hold a whole number of source
  // rows), the resize maps every pixel exactly as on the whole square, without allocating it: a 20000 x 20
  // image would make a 1.2 GB square.
  const long long step = input_size / std::gcd(side, input_size);
  const long long reached = (static_cast<long long>(short_side) * input_size + side - 1) / side + 1;
  const long long out_rows = std::min<long long>(input_size, (reached + step - 1) / step * step);
  const int src_rows = static_cast<int>(std::min<long long>(side, out_rows * side / input_size));
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, 0, wide ? src_rows - image.rows : 0, 0, wide ? 0 : src_rows - image.cols,
                     cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::Mat resized = padded;
  const cv::Size to =
      wide ? cv::Size(input_size, static_cast<int>(out_rows)) : cv::Size(static_cast<int>(out_rows), input_size);
  if (side != input_size) cv::resize(padded, resized, to, 0, 0, interpolation);
  cv::Mat out;
  cv::copyMakeBorder(resized, out, 0, input_size - resized.rows, 0, input_size - resized.cols, cv::BORDER_CONSTANT,
                     cv::Scalar::all(0));
  return out;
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
