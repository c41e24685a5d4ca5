#include "ragrasp/io/image_tensor.h"

#include <cstdint>

namespace ragrasp {

torch::Tensor image_to_tensor(const cv::Mat& bgr) {
  torch::Tensor out = torch::empty({3, bgr.rows, bgr.cols});
  write_image_tensor(bgr, out);
  return out;
}

void write_image_tensor(const cv::Mat& bgr, torch::Tensor out) {
  TORCH_CHECK(bgr.type() == CV_8UC3, "expected an 8-bit 3-channel image");
  TORCH_CHECK(out.is_contiguous() && out.scalar_type() == torch::kFloat && out.dim() == 3 && out.size(0) == 3 &&
                  out.size(1) == bgr.rows && out.size(2) == bgr.cols,
              "write_image_tensor: expected a contiguous float [3, ", bgr.rows, ", ", bgr.cols, "], got ", out.sizes());
  const std::size_t plane = static_cast<std::size_t>(bgr.rows) * bgr.cols;
  float* r = out.data_ptr<float>();
  float* g = r + plane;
  float* b = g + plane;
  for (int y = 0; y < bgr.rows; ++y) {
    const std::uint8_t* p = bgr.ptr<std::uint8_t>(y);
    const std::size_t row = static_cast<std::size_t>(y) * bgr.cols;
    for (int x = 0; x < bgr.cols; ++x, p += 3) {
      b[row + x] = static_cast<float>(p[0]) / 255.0f;
      g[row + x] = static_cast<float>(p[1]) / 255.0f;
      r[row + x] = static_cast<float>(p[2]) / 255.0f;
    }
  }
}

}  // namespace ragrasp
