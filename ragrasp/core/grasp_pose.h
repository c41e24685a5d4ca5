#pragma once
// From a grasp in image pixels to a grasp a robot can execute (docs/deployment.md, "At the robot"): the
// depth at the grasp, its centre in metres in the camera frame (OpenCV's: x right, y down, z forward) and,
// given the camera's pose, in the robot frame; the rotation about the approach axis; the opening and the jaw
// size in metres. A grasp without valid depth, or wider than the gripper opens, is flagged, never guessed.
#include <array>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "ragrasp/core/grasp.h"

namespace ragrasp {

// A pinhole depth camera (camera.yaml; docs/deployment.md lists its keys). Image coordinates are the grasp
// rectangles' (ragrasp/core/grasp.h): pixel (row i, column j) covers [j, j + 1) x [i, i + 1), its centre is
// (j + 0.5, i + 0.5), and a point (u, v) at depth Z is X = (u - cx) Z / fx, Y = (v - cy) Z / fy. The middle
// of a 640 x 480 image is (cx, cy) = (320, 240).
struct Camera {
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  double depth_scale = 0.001;             // metres per depth unit (0.001: millimetres)
  // Row-major 4x4 transform taking camera-frame points into the robot frame, when known.
  std::optional<std::array<double, 16>> camera_to_robot;
  std::optional<double> max_opening;  // the gripper's largest opening, metres
};

// Reads camera.yaml: fx, fy, cx, cy (required), depth_scale, camera_to_robot (16 numbers, row by row),
// max_opening. Throws ConfigError naming the file and the key (unknown or missing keys, non-positive focal
// lengths or depth scale, a transform that is not 16 finite numbers with a rotation part that is orthonormal
// to 1e-6, not a reflection, and a last row 0 0 0 1, a non-positive opening).
Camera load_camera(const std::string& path);
// The same for camera.yaml's text (an upload); `origin` stands for the file in errors.
Camera parse_camera(const std::string& yaml, const std::string& origin);
// Writes camera.yaml atomically; load_camera reads back the same values.
void save_camera(const Camera& camera, const std::string& path);

struct GraspPose {
  bool depth_valid = false;               // false: no valid depth under the grasp; the metric fields below are unset
  double depth = 0;                       // metres along the optical axis: the median of the valid pixels it used
  int depth_pixels = 0;                   // how many valid depth pixels the median took
  std::array<double, 3> centre_camera{};  // metres
  std::optional<std::array<double, 3>> centre_robot;
  // The jaws close along this unit vector (perpendicular to the approach axis, the camera's +z); the
  // rotation about the approach axis is its angle from the camera's +x towards +y, degrees in [0, 180).
  std::array<double, 3> closing_axis_camera{};
  double rotation_deg = 0;
  std::optional<std::array<double, 3>> closing_axis_robot, approach_axis_robot;
  double opening = 0, jaw_size = 0;  // metres: the grasp's w and h at its depth
  bool too_wide = false;             // opening > the camera's max_opening
};

// `depth` holds depth units (CV_16U, or CV_32F in units too); 0 (or less), NaN and infinities are missing. The
// depth is the surface's at the grasp's centre: the median of the 49 valid pixels nearest the centre (fewer
// where there are fewer) inside the grasp's central h x h square (between the jaws, where the object is),
// widened to the whole rectangle when that square has fewer than 5 valid pixels. A pixel is inside when its
// centre is; the rectangle may reach past the image. The median of CV_16U units is interpolated within the
// middle unit (as for grouped data), so that it is not rounded to a whole unit. Throws std::invalid_argument
// when `depth` is empty or of another type.
GraspPose grasp_pose(const Grasp& grasp_in_image, const cv::Mat& depth, const Camera& camera);

}  // namespace ragrasp
