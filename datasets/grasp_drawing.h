#pragma once
// Drawing grasps the way the paper draws them: the two jaw edges (the short sides, where the fingers sit)
// in one colour, the two opening edges (the long sides, along which the gripper closes) in another.
#include <opencv2/core.hpp>

#include <vector>

#include "ragrasp/core/grasp.h"

namespace ragrasp {

struct GraspStyle {
  cv::Scalar jaw{0, 0, 255};        // BGR red
  cv::Scalar opening{255, 128, 0};  // BGR blue
  int thickness = 2;
};

void draw_grasp(cv::Mat& bgr, const Grasp& g, const GraspStyle& style = {});
void draw_grasps(cv::Mat& bgr, const std::vector<Grasp>& grasps, const GraspStyle& style = {});

}  // namespace ragrasp
