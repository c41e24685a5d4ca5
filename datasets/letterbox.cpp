#include "datasets/letterbox.h"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace ragrasp {

namespace {

// Whether the image's width (rather than its height) decides the scale: w / W >= h / H.
bool width_limits(int width, int height, ImageSize input) {
  return static_cast<long long>(width) * input.height >= static_cast<long long>(height) * input.width;
}

}  // namespace

Letterbox letterbox_for(ImageSize source, ImageSize input) {
  if (source.width <= 0 || source.height <= 0 || input.width <= 0 || input.height <= 0)
    throw std::invalid_argument("letterbox: image and input sizes must be positive");
  Letterbox box;
  box.source = source;
  box.input = input;
  box.scale = width_limits(source.width, source.height, input) ? static_cast<double>(input.width) / source.width
                                                               : static_cast<double>(input.height) / source.height;
  return box;
}

cv::Mat letterbox_image(const cv::Mat& image, ImageSize input, int interpolation) {
  if (image.empty()) throw std::invalid_argument("letterbox: empty image");
  if (input.width <= 0 || input.height <= 0) throw std::invalid_argument("letterbox: the input size must be positive");
  // The long axis (the one that decides the scale) fills the input; the other is padded at its end.
  const bool wide = width_limits(image.cols, image.rows, input);  // padded at the bottom (else at the right)
  const int side = wide ? image.cols : image.rows, short_side = wide ? image.rows : image.cols;
  const int to_long = wide ? input.width : input.height, to_short = wide ? input.height : input.width;
  // The padded canvas (the image padded to the input's shape) is black, and so is the output beyond what the
  // image reaches. Padding only as far as those output rows need, in a whole number of output rows (`step` of
  // them hold a whole number of source rows), the resize maps every pixel exactly as on the whole canvas,
  // without allocating it: a 20000 x 20 image would make a 1.2 GB square. Rows past the input (where a step
  // overshoots it) are black padding and are cut off.
  const long long step = to_long / std::gcd(side, to_long);
  const long long reached = (static_cast<long long>(short_side) * to_long + side - 1) / side + 1;
  const long long out_rows = std::min<long long>((reached + step - 1) / step * step,
                                                 (static_cast<long long>(to_short) + step - 1) / step * step);
  const int src_rows = static_cast<int>(out_rows * side / to_long);
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, 0, wide ? src_rows - image.rows : 0, 0, wide ? 0 : src_rows - image.cols,
                     cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::Mat resized = padded;
  const cv::Size to =
      wide ? cv::Size(to_long, static_cast<int>(out_rows)) : cv::Size(static_cast<int>(out_rows), to_long);
  if (side != to_long) cv::resize(padded, resized, to, 0, 0, interpolation);
  const cv::Mat kept =
      resized(cv::Rect(0, 0, std::min(resized.cols, input.width), std::min(resized.rows, input.height)));
  cv::Mat out;
  cv::copyMakeBorder(kept, out, 0, input.height - kept.rows, 0, input.width - kept.cols, cv::BORDER_CONSTANT,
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
