#pragma once
// The grasps of one image as JSON, the same for `ragrasp detect --json` and `ragrasp serve`
// (docs/deployment.md, "At the robot"): each grasp in the image's own pixels (theta in degrees) and, given a
// depth image and a camera, its metric pose.
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "ragrasp/core/grasp_pose.h"
#include "ragrasp/deploy/predictor.h"

namespace ragrasp {

// The detection options as the JSON's "selection".
nlohmann::ordered_json selection_json(const DetectOptions& options);

// {"image_size": [w, h], "selection": ..., "detections": [{confidence, cx, cy, w, h, theta[, pose]}],
// "outside_image": n}. With `camera`, `depth` (the image's size, checked by the caller) gives every grasp a
// "pose": {"depth_valid": false} where none was measured, else the fields of GraspPose in metres.
nlohmann::ordered_json grasps_json(const ImageDetections& result, const cv::Size& image_size,
                                   const DetectOptions& options, const cv::Mat& depth = {},
                                   const Camera* camera = nullptr);

// Throws std::runtime_error naming `depth_name` when a depth image is not single-channel, holds neither 16-bit
// nor float values, or is not the size of the colour image it goes with.
void check_depth_matches(const cv::Mat& depth, const cv::Size& image_size, const std::string& depth_name);

}  // namespace ragrasp
