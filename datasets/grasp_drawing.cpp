#include "datasets/grasp_drawing.h"

#include <opencv2/imgproc.hpp>

namespace ragrasp {

void draw_grasp(cv::Mat& bgr, const Grasp& g, const GraspStyle& style) {
  const auto c = corners(g);
  auto pt = [&](int i) { return cv::Point2d(c[i].x, c[i].y); };
  // corners(): 0-1 and 2-3 run along w (opening edges), 1-2 and 3-0 along h (jaw edges).
  cv::line(bgr, pt(0), pt(1), style.opening, style.thickness, cv::LINE_AA);
  cv::line(bgr, pt(2), pt(3), style.opening, style.thickness, cv::LINE_AA);
  cv::line(bgr, pt(1), pt(2), style.jaw, style.thickness, cv::LINE_AA);
  cv::line(bgr, pt(3), pt(0), style.jaw, style.thickness, cv::LINE_AA);
}

void draw_grasps(cv::Mat& bgr, const std::vector<Grasp>& grasps, const GraspStyle& style) {
  // Least confident first, so that the best grasp ends up on top.
  for (auto it = grasps.rbegin(); it != grasps.rend(); ++it) draw_grasp(bgr, *it, style);
}

}  // namespace ragrasp
