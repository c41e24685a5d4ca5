#include "ragrasp/image_tensor.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <filesystem>

namespace ragrasp {

torch::Tensor image_to_tensor(const cv::Mat& bgr) {
  TORCH_CHECK(bgr.type() == CV_8UC3, "expected an 8-bit 3-channel image");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  auto t = torch::from_blob(rgb.data, {rgb.rows, rgb.cols, 3}, torch::kUInt8);
  return t.permute({2, 0, 1}).to(torch::kFloat).div_(255.0).contiguous();
}

cv::Mat read_image(const std::string& path) {
  if (!std::filesystem::exists(path)) throw std::runtime_error(path + ": no such image");
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  if (image.empty()) throw std::runtime_error(path + ": not a readable image (corrupt or unsupported format)");
  return image;
}

}  // namespace ragrasp
