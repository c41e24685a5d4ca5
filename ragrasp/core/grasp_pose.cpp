#include "ragrasp/core/grasp_pose.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/yaml_section.h"

namespace ragrasp {

namespace {

using Vec3 = std::array<double, 3>;
using RigidTransform = std::array<double, 16>;

// Below this many valid pixels the central square does not say where the object is.
constexpr int kMinSquarePixels = 5;
// The depth is read from this many valid pixels nearest the grasp's centre, about a 7 x 7 patch: fewer leave
// more sensor noise in the median, more take in the object's curvature (the median of a fruit's whole h x h
// square lies some 4 mm behind the surface at the centre).
constexpr size_t kCentrePixels = 49;
// How far the rotation part of camera_to_robot may be from orthonormal.
constexpr double kOrthonormalTolerance = 1e-6;

bool valid_depth(double d) { return std::isfinite(d) && d > 0; }

Check<double> finite() {
  return [](const double& v) { return std::isfinite(v); };
}

struct DepthSample {
  double distance2;  // of the pixel's centre from the grasp's, squared pixels
  double units;
};

// The valid pixels whose centre lies inside the rectangle of half sizes `half_w` along the grasp's w edge and
// `half_h` across it, about the grasp's centre.
template <typename T>
std::vector<DepthSample> samples_in(const cv::Mat& depth, const Grasp& g, double half_w, double half_h) {
  const double c = std::cos(g.theta), s = std::sin(g.theta);
  const double reach = std::hypot(half_w, half_h);
  const int y0 = std::max(0, static_cast<int>(std::floor(g.cy - reach)));
  const int y1 = std::min(depth.rows - 1, static_cast<int>(std::ceil(g.cy + reach)));
  const int x0 = std::max(0, static_cast<int>(std::floor(g.cx - reach)));
  const int x1 = std::min(depth.cols - 1, static_cast<int>(std::ceil(g.cx + reach)));
  std::vector<DepthSample> out;
  for (int y = y0; y <= y1; ++y) {
    const T* row = depth.ptr<T>(y);
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - g.cx, dy = y + 0.5 - g.cy;
      if (std::fabs(dx * c + dy * s) > half_w || std::fabs(-dx * s + dy * c) > half_h) continue;
      const double d = static_cast<double>(row[x]);
      if (valid_depth(d)) out.push_back({dx * dx + dy * dy, d});
    }
  }
  return out;
}

std::vector<DepthSample> samples_in(const cv::Mat& depth, const Grasp& g, double half_w, double half_h) {
  return depth.type() == CV_16UC1 ? samples_in<uint16_t>(depth, g, half_w, half_h)
                                  : samples_in<float>(depth, g, half_w, half_h);
}

// The depths of the kCentrePixels samples nearest the centre (all of them when there are fewer).
std::vector<double> nearest_depths(std::vector<DepthSample> samples) {
  if (samples.size() > kCentrePixels) {
    const auto cut = samples.begin() + static_cast<std::ptrdiff_t>(kCentrePixels);
    std::nth_element(samples.begin(), cut, samples.end(),
                     [](const DepthSample& a, const DepthSample& b) { return a.distance2 < b.distance2; });
    samples.erase(cut, samples.end());
  }
  std::vector<double> out;
  for (const DepthSample& s : samples) out.push_back(s.units);
  return out;
}

// The median (the mean of the middle two of an even count); `values` is reordered. Not empty.
double median(std::vector<double>& values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(values.begin(), mid));
}

// The median of whole depth units, interpolated within the middle unit as for grouped data: a median that is
// itself a whole unit would be up to half a unit (0.5 mm) off the surface the noise spreads around. `values`
// is reordered. Not empty.
double unit_median(std::vector<double>& values) {
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  const double m = *mid;
  const auto below = std::count_if(values.begin(), values.end(), [m](double v) { return v < m; });
  const auto at = std::count(values.begin(), values.end(), m);
  return m - 0.5 + (values.size() / 2.0 - static_cast<double>(below)) / static_cast<double>(at);
}

Vec3 rotate(const RigidTransform& t, const Vec3& v) {
  Vec3 out{};
  for (int r = 0; r < 3; ++r) out[r] = t[4 * r] * v[0] + t[4 * r + 1] * v[1] + t[4 * r + 2] * v[2];
  return out;
}

Vec3 transform_point(const RigidTransform& t, const Vec3& p) {
  Vec3 out = rotate(t, p);
  for (int r = 0; r < 3; ++r) out[r] += t[4 * r + 3];
  return out;
}

// What is wrong with a camera-to-robot transform, or "" when nothing is.
std::string transform_problem(const RigidTransform& t) {
  if (t[12] != 0 || t[13] != 0 || t[14] != 0 || t[15] != 1)
    return fmt::format("has the last row {} {} {} {}: a rigid transform's is 0 0 0 1", t[12], t[13], t[14], t[15]);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;  // column i . column j of the rotation part
      for (int r = 0; r < 3; ++r) dot += t[4 * r + i] * t[4 * r + j];
      if (std::fabs(dot - (i == j)) > kOrthonormalTolerance)
        return fmt::format("has a rotation part that is not orthonormal (column {} . column {} = {})", i + 1, j + 1,
                           dot);
    }
  const double det =
      t[0] * (t[5] * t[10] - t[6] * t[9]) - t[1] * (t[4] * t[10] - t[6] * t[8]) + t[2] * (t[4] * t[9] - t[5] * t[8]);
  if (det < 0) return "has a rotation part that is a reflection (determinant -1)";
  return "";
}

}  // namespace

namespace {

Camera camera_of(const YAML::Node& root, const std::string& origin) {
  Section top(root, origin, "");
  std::optional<double> fx, fy, cx, cy;
  std::optional<std::vector<double>> transform;
  Camera camera;
  top.value("fx", fx, positive<double>(), "a positive focal length in pixels");
  top.value("fy", fy, positive<double>(), "a positive focal length in pixels");
  top.value("cx", cx, finite(), "a finite number of pixels");
  top.value("cy", cy, finite(), "a finite number of pixels");
  top.value("depth_scale", camera.depth_scale, positive<double>(), "a positive number of metres per depth unit");
  top.value("camera_to_robot", transform, Check<std::vector<double>>([](const std::vector<double>& t) {
              return t.size() == 16 && std::all_of(t.begin(), t.end(), [](double v) { return std::isfinite(v); });
            }),
            "16 finite numbers: a 4x4 transform, row by row");
  top.value("max_opening", camera.max_opening, positive<double>(), "a positive opening in metres");
  top.finish();
  for (const auto& [key, value] : {std::pair{"fx", fx}, {"fy", fy}, {"cx", cx}, {"cy", cy}})
    if (!value) top.fail(key, "is missing: every camera file gives fx, fy, cx and cy");
  camera.fx = *fx, camera.fy = *fy, camera.cx = *cx, camera.cy = *cy;
  if (transform) {
    RigidTransform t{};
    std::copy(transform->begin(), transform->end(), t.begin());
    const std::string problem = transform_problem(t);
    if (!problem.empty()) top.fail("camera_to_robot", problem);
    camera.camera_to_robot = t;
  }
  return camera;
}

}  // namespace

Camera load_camera(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw ConfigError(fmt::format("{}: no such camera file", path));
  return camera_of(parse_mapping([&] { return YAML::LoadFile(path); }, path), path);
}

Camera parse_camera(const std::string& yaml, const std::string& origin) {
  return camera_of(parse_mapping([&] { return YAML::Load(yaml); }, origin), origin);
}

void save_camera(const Camera& camera, const std::string& path) {
  // Numbers in the shortest form that reads back as the same value.
  const auto number = [](double v) { return fmt::format("{}", v); };
  YAML::Emitter out;
  out << YAML::BeginMap;
  for (const auto& [key, value] : {std::pair{"fx", camera.fx},
                                   {"fy", camera.fy},
                                   {"cx", camera.cx},
                                   {"cy", camera.cy},
                                   {"depth_scale", camera.depth_scale}})
    out << YAML::Key << key << YAML::Value << number(value);
  if (camera.camera_to_robot) {
    out << YAML::Key << "camera_to_robot" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (double v : *camera.camera_to_robot) out << number(v);
    out << YAML::EndSeq;
  }
  if (camera.max_opening) out << YAML::Key << "max_opening" << YAML::Value << number(*camera.max_opening);
  out << YAML::EndMap;
  if (!out.good()) throw std::logic_error("save_camera: " + out.GetLastError());
  write_file_atomically(path, std::string(out.c_str()) + "\n");
}

GraspPose grasp_pose(const Grasp& grasp_in_image, const cv::Mat& depth, const Camera& camera) {
  if (depth.empty()) throw std::invalid_argument("grasp_pose: the depth image is empty");
  if (depth.type() != CV_16UC1 && depth.type() != CV_32FC1)
    throw std::invalid_argument(
        fmt::format("grasp_pose: a depth image of OpenCV type {}: CV_16UC1 or CV_32FC1 expected", depth.type()));
  const Grasp& g = grasp_in_image;
  GraspPose pose;
  std::vector<DepthSample> samples = samples_in(depth, g, g.h / 2, g.h / 2);
  if (static_cast<int>(samples.size()) < kMinSquarePixels) samples = samples_in(depth, g, g.w / 2, g.h / 2);
  if (samples.empty()) return pose;
  std::vector<double> depths = nearest_depths(std::move(samples));
  pose.depth_valid = true;
  pose.depth_pixels = static_cast<int>(depths.size());
  const double z = (depth.type() == CV_16UC1 ? unit_median(depths) : median(depths)) * camera.depth_scale;
  pose.depth = z;
  pose.centre_camera = {(g.cx - camera.cx) * z / camera.fx, (g.cy - camera.cy) * z / camera.fy, z};
  // An image direction (c, s) at depth z spans (c z / fx, s z / fy) metres per pixel of length.
  const double c = std::cos(g.theta), s = std::sin(g.theta);
  pose.opening = g.w * z * std::hypot(c / camera.fx, s / camera.fy);
  pose.jaw_size = g.h * z * std::hypot(s / camera.fx, c / camera.fy);
  const double ax = c / camera.fx, ay = s / camera.fy, norm = std::hypot(ax, ay);
  pose.closing_axis_camera = {ax / norm, ay / norm, 0};
  pose.rotation_deg = wrap_180(std::atan2(ay, ax) * 180 / kPi);
  if (camera.camera_to_robot) {
    const RigidTransform& t = *camera.camera_to_robot;
    pose.centre_robot = transform_point(t, pose.centre_camera);
    pose.closing_axis_robot = rotate(t, pose.closing_axis_camera);
    pose.approach_axis_robot = rotate(t, {0, 0, 1});
  }
  pose.too_wide = camera.max_opening && pose.opening > *camera.max_opening;
  return pose;
}

}  // namespace ragrasp
