#include "ragrasp/deploy/grasp_json.h"

#include <fmt/format.h>

#include <stdexcept>

namespace ragrasp {

namespace {

nlohmann::ordered_json pose_json(const GraspPose& p) {
  nlohmann::ordered_json j = {{"depth_valid", p.depth_valid}};
  if (!p.depth_valid) return j;
  j["depth_m"] = p.depth;
  j["depth_pixels"] = p.depth_pixels;
  j["centre_camera_m"] = p.centre_camera;
  if (p.centre_robot) j["centre_robot_m"] = *p.centre_robot;
  j["rotation_deg"] = p.rotation_deg;
  j["closing_axis_camera"] = p.closing_axis_camera;
  if (p.closing_axis_robot) j["closing_axis_robot"] = *p.closing_axis_robot;
  if (p.approach_axis_robot) j["approach_axis_robot"] = *p.approach_axis_robot;
  j["opening_m"] = p.opening;
  j["jaw_size_m"] = p.jaw_size;
  j["too_wide"] = p.too_wide;
  return j;
}

}  // namespace

nlohmann::ordered_json selection_json(const DetectOptions& options) {
  nlohmann::ordered_json j = {{"max_grasps", options.nms.max_grasps},
                              {"min_confidence", options.nms.min_confidence},
                              {"nms", options.suppress}};
  if (options.suppress) {
    j["nms_iou"] = options.nms.iou;
    j["nms_angle_deg"] = options.nms.angle_deg;
  }
  return j;
}

nlohmann::ordered_json grasps_json(const ImageDetections& result, const cv::Size& image_size,
                                   const DetectOptions& options, const cv::Mat& depth, const Camera* camera) {
  nlohmann::ordered_json detections = nlohmann::ordered_json::array();
  for (const Detection& d : result.detections) {
    const Grasp& g = d.grasp;
    nlohmann::ordered_json one = {{"confidence", d.confidence},    {"cx", g.cx}, {"cy", g.cy}, {"w", g.w}, {"h", g.h},
                                  {"theta", g.theta * 180.0 / kPi}};
    if (camera) one["pose"] = pose_json(grasp_pose(g, depth, *camera));
    detections.push_back(std::move(one));
  }
  return {{"image_size", {image_size.width, image_size.height}},
          {"selection", selection_json(options)},
          {"detections", detections},
          {"outside_image", result.outside_image}};
}

void check_depth_matches(const cv::Mat& depth, const cv::Size& image_size, const std::string& depth_name) {
  if (depth.channels() != 1)
    throw std::runtime_error(
        fmt::format("{}: a depth image has one channel, this one has {}", depth_name, depth.channels()));
  if (depth.depth() != CV_16U && depth.depth() != CV_32F)
    throw std::runtime_error(
        fmt::format("{}: a depth image holds 16-bit unsigned integers or 32-bit floats, this one {}-bit {}", depth_name,
                    8 * depth.elemSize1(),
                    depth.depth() == CV_8U    ? "unsigned integers"
                    : depth.depth() <= CV_32S ? "signed integers"
                                              : "floats"));
  if (depth.size() != image_size)
    throw std::runtime_error(fmt::format("{}: depth is {} x {}, the image {} x {}: they must be the same size",
                                         depth_name, depth.cols, depth.rows, image_size.width, image_size.height));
}

}  // namespace ragrasp
