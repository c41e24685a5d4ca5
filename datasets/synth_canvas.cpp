#include "datasets/synth_canvas.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace ragrasp {

Layer blank_layer(cv::Rect roi) {
  Layer layer;
  layer.roi = roi;
  layer.colour = cv::Mat::zeros(roi.size(), CV_32FC3);
  layer.alpha = cv::Mat::zeros(roi.size(), CV_32F);
  layer.height = cv::Mat::zeros(roi.size(), CV_32F);
  return layer;
}

void composite(const Layer& layer, cv::Mat& canvas, cv::Mat& height_map) {
  const cv::Rect box = layer.roi & cv::Rect(0, 0, canvas.cols, canvas.rows);
  for (int y = box.y; y < box.y + box.height; ++y) {
    const int ly = y - layer.roi.y;
    const float* a = layer.alpha.ptr<float>(ly);
    const cv::Vec3f* c = layer.colour.ptr<cv::Vec3f>(ly);
    const float* h = layer.height.ptr<float>(ly);
    cv::Vec3f* out = canvas.ptr<cv::Vec3f>(y);
    float* hm = height_map.ptr<float>(y);
    for (int x = box.x; x < box.x + box.width; ++x) {
      const int lx = x - layer.roi.x;
      const float alpha = a[lx];
      if (alpha <= 0) continue;
      out[x] = out[x] * (1 - alpha) + c[lx] * alpha;
      if (alpha >= 0.5f) hm[x] = h[lx];
    }
  }
}

void stamp_mask(const Layer& layer, cv::Mat& mask, uchar value) {
  const cv::Rect box = layer.roi & cv::Rect(0, 0, mask.cols, mask.rows);
  for (int y = box.y; y < box.y + box.height; ++y) {
    const float* a = layer.alpha.ptr<float>(y - layer.roi.y);
    uchar* m = mask.ptr<uchar>(y);
    for (int x = box.x; x < box.x + box.width; ++x)
      if (a[x - layer.roi.x] >= 0.5f) m[x] = value;
  }
}

void cast_shadow(const Layer& layer, const Light& light, float strength, cv::Mat& shadow) {
  double top = 0;
  cv::minMaxLoc(layer.height, nullptr, &top);
  // One shift for the whole object (its mean top height): enough for a blurred shadow.
  const double reach = 0.6 * top / std::max(light.z, 0.3);
  const int dx = static_cast<int>(std::lround(-light.x * reach)), dy = static_cast<int>(std::lround(-light.y * reach));
  const cv::Rect shifted = layer.roi + cv::Point(dx, dy);
  const cv::Rect box = shifted & cv::Rect(0, 0, shadow.cols, shadow.rows);
  for (int y = box.y; y < box.y + box.height; ++y) {
    const float* a = layer.alpha.ptr<float>(y - shifted.y);
    float* s = shadow.ptr<float>(y);
    for (int x = box.x; x < box.x + box.width; ++x) s[x] = std::max(s[x], a[x - shifted.x] * strength);
  }
}

void smooth_noise(cv::Size size, double cell, SynthRng& rng, cv::Mat& out) { smooth_noise(size, cell, cell, rng, out); }

void smooth_noise(cv::Size size, double cell_x, double cell_y, SynthRng& rng, cv::Mat& out) {
  const int gw = static_cast<int>(std::ceil(size.width / cell_x)) + 3,
            gh = static_cast<int>(std::ceil(size.height / cell_y)) + 3;
  thread_local cv::Mat grid, big;
  grid.create(gh, gw, CV_32F);
  for (int y = 0; y < gh; ++y)
    for (int x = 0; x < gw; ++x) grid.at<float>(y, x) = static_cast<float>(rng.uniform());
  cv::resize(grid, big, cv::Size(static_cast<int>(gw * cell_x), static_cast<int>(gh * cell_y)), 0, 0, cv::INTER_CUBIC);
  // Skip the border cells, where cubic interpolation overshoots.
  big(cv::Rect(static_cast<int>(cell_x), static_cast<int>(cell_y), size.width, size.height)).copyTo(out);
  cv::max(out, 0.0, out);
  cv::min(out, 1.0, out);
}

}  // namespace ragrasp
