// Metric grasp poses: known values on constructed depth planes, missing and wrong depth, the robot frame,
// camera.yaml and its errors, and poses on synthetic scenes against their noise-free surface.
#include "ragrasp/core/grasp_pose.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "datasets/synth_scenes.h"
#include "ragrasp/core/config.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

constexpr double kTight = 1e-12;

double rad(double degrees) { return degrees * kPi / 180.0; }

// fx != fy, so that every formula has to take the right one.
Camera test_camera() {
  Camera c;
  c.fx = 500, c.fy = 400, c.cx = 320, c.cy = 240;
  return c;
}

cv::Mat plane(uint16_t millimetres) { return cv::Mat(480, 640, CV_16U, cv::Scalar(millimetres)); }

// At (400, 300), 80 and 60 pixels from the principal point; 100 x 20 pixels.
Grasp test_grasp(double theta_deg) { return {400, 300, 100, 20, rad(theta_deg)}; }

void expect_vec(const std::array<double, 3>& got, const std::array<double, 3>& want, double tol = kTight) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], want[i], tol) << "component " << i;
}

TEST(GraspPose, FlatPlaneKnownValues) {
  const GraspPose p = grasp_pose(test_grasp(0), plane(800), test_camera());
  ASSERT_TRUE(p.depth_valid);
  EXPECT_DOUBLE_EQ(p.depth, 0.8);
  EXPECT_EQ(p.depth_pixels, 49);
  expect_vec(p.centre_camera, {80 * 0.8 / 500, 60 * 0.8 / 400, 0.8});  // 0.128, 0.12, 0.8
  EXPECT_NEAR(p.opening, 100 * 0.8 / 500, kTight);                     // the w edge runs along x: fx
  EXPECT_NEAR(p.jaw_size, 20 * 0.8 / 400, kTight);                     // the h edge along y: fy
  expect_vec(p.closing_axis_camera, {1, 0, 0});
  EXPECT_NEAR(p.rotation_deg, 0, kTight);
  EXPECT_FALSE(p.centre_robot || p.closing_axis_robot || p.approach_axis_robot);
  EXPECT_FALSE(p.too_wide);
}

TEST(GraspPose, RotationOpeningAndJawWithUnequalFocalLengths) {
  // A pixel is 1/500 of the depth wide and 1/400 high: a 45 degree edge in the image is steeper in metres,
  // (4, 5) / sqrt(41) of a unit, at atan(5/4) = 51.34 degrees.
  const double diagonal = std::sqrt(0.5 * (1.0 / (500 * 500) + 1.0 / (400 * 400)));  // metres per pixel at 1 m
  struct Case {
    double theta, rotation, opening, jaw;
    std::array<double, 3> axis;
  };
  const double k = 1 / std::sqrt(41.0);
  const Case cases[] = {
      {0, 0, 100 * 0.8 / 500, 20 * 0.8 / 400, {1, 0, 0}},
      {45, std::atan(1.25) * 180 / kPi, 80 * diagonal, 16 * diagonal, {4 * k, 5 * k, 0}},
      {90, 90, 100 * 0.8 / 400, 20 * 0.8 / 500, {0, 1, 0}},
      {135, 180 - std::atan(1.25) * 180 / kPi, 80 * diagonal, 16 * diagonal, {-4 * k, 5 * k, 0}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.theta);
    const GraspPose p = grasp_pose(test_grasp(c.theta), plane(800), test_camera());
    EXPECT_NEAR(p.rotation_deg, c.rotation, 1e-9);
    EXPECT_NEAR(p.opening, c.opening, kTight);
    EXPECT_NEAR(p.jaw_size, c.jaw, kTight);
    expect_vec(p.closing_axis_camera, c.axis);
    expect_vec(p.centre_camera, {0.128, 0.12, 0.8});
  }
  EXPECT_NEAR(cases[1].opening, 0.02 * std::sqrt(82.0), kTight);  // 0.1811 m
  // With square pixels the rotation is the image angle, wrapped into [0, 180).
  Camera square = test_camera();
  square.fy = 500;
  for (double theta : {0.0, 30.0, 45.0, 90.0, 135.0, 179.0})
    EXPECT_NEAR(grasp_pose(test_grasp(theta), plane(800), square).rotation_deg, theta, 1e-9);
  EXPECT_NEAR(grasp_pose(test_grasp(-30), plane(800), square).rotation_deg, 150, 1e-9);
}

TEST(GraspPose, MissingPixelsAreIgnored) {
  // Two pixels in three missing: the 49 valid pixels nearest the centre still read 800.
  cv::Mat sparse = plane(800);
  for (int y = 0; y < sparse.rows; ++y)
    for (int x = 0; x < sparse.cols; ++x)
      if ((x + y) % 3) sparse.at<uint16_t>(y, x) = 0;
  GraspPose p = grasp_pose(test_grasp(30), sparse, test_camera());
  EXPECT_DOUBLE_EQ(p.depth, 0.8);
  EXPECT_EQ(p.depth_pixels, 49);

  // The central 20 x 20 square all missing, the rest of the rectangle at 700, 999 outside it: the rectangle's
  // pixels count, the ones outside do not.
  cv::Mat holed = plane(999);
  holed(cv::Rect(350, 290, 100, 20)).setTo(700);  // test_grasp(0): x 350..450, y 290..310
  holed(cv::Rect(390, 290, 20, 20)).setTo(0);
  p = grasp_pose(test_grasp(0), holed, test_camera());
  ASSERT_TRUE(p.depth_valid);
  EXPECT_DOUBLE_EQ(p.depth, 0.7);
  EXPECT_EQ(p.depth_pixels, 49);

  // Four valid pixels in the square are too few: the rectangle's 49 nearest are taken instead, those four
  // among them. The median class is [699.5, 700.5), where the 24.5th of its 45 values lies at 699.5 + 24.5 / 45.
  holed.at<uint16_t>(300, 400) = holed.at<uint16_t>(300, 401) = holed.at<uint16_t>(301, 400) = 850;
  holed.at<uint16_t>(301, 401) = 850;
  p = grasp_pose(test_grasp(0), holed, test_camera());
  EXPECT_EQ(p.depth_pixels, 49);
  EXPECT_NEAR(p.depth, (699.5 + 24.5 / 45) / 1000, kTight);
  // Five are enough: they are the nearest, and the median takes the 49 nearest.
  holed.at<uint16_t>(302, 400) = 850;
  const GraspPose five = grasp_pose(test_grasp(0), holed, test_camera());
  EXPECT_EQ(five.depth_pixels, 5);
  EXPECT_DOUBLE_EQ(five.depth, 0.85);

  // Nothing valid in the rectangle: no depth, and no metric field set, whatever the camera knows.
  cv::Mat empty = plane(999);
  empty(cv::Rect(350, 290, 100, 20)).setTo(0);
  Camera camera = test_camera();
  camera.camera_to_robot = std::array<double, 16>{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  camera.max_opening = 1e-6;
  p = grasp_pose(test_grasp(0), empty, camera);
  EXPECT_FALSE(p.depth_valid);
  EXPECT_EQ(p.depth, 0);
  EXPECT_EQ(p.depth_pixels, 0);
  expect_vec(p.centre_camera, {0, 0, 0}, 0);
  expect_vec(p.closing_axis_camera, {0, 0, 0}, 0);
  EXPECT_EQ(p.rotation_deg, 0);
  EXPECT_EQ(p.opening, 0);
  EXPECT_EQ(p.jaw_size, 0);
  EXPECT_FALSE(p.centre_robot || p.closing_axis_robot || p.approach_axis_robot);
  EXPECT_FALSE(p.too_wide);
}

TEST(GraspPose, PixelsOutsideTheImageAreIgnored) {
  // Centred on the corner: a quarter of the square lies in the image.
  const Grasp corner{0, 0, 100, 20, rad(20)};
  const GraspPose p = grasp_pose(corner, plane(800), test_camera());
  ASSERT_TRUE(p.depth_valid);
  EXPECT_DOUBLE_EQ(p.depth, 0.8);
  expect_vec(p.centre_camera, {-320 * 0.8 / 500, -240 * 0.8 / 400, 0.8});
  EXPECT_FALSE(grasp_pose({-100, -100, 100, 20, 0}, plane(800), test_camera()).depth_valid);
}

TEST(GraspPose, MedianResistsOutliers) {
  // Centred on a pixel's centre: the 49 pixels nearest it are those within 4 pixels (Gauss's circle).
  const Grasp g{400.5, 300.5, 100, 20, 0};
  cv::Mat depth = plane(800);
  for (int i = 0; i < 4; ++i) {
    depth.at<uint16_t>(299 + i, 399) = 5000;  // a reflection
    depth.at<uint16_t>(299 + i, 401) = 100;   // a speck of dust on the lens
  }
  depth.at<uint16_t>(301, 404) = 100;  // 17 squared pixels away: beyond the 49 nearest
  GraspPose p = grasp_pose(g, depth, test_camera());
  EXPECT_EQ(p.depth_pixels, 49);
  EXPECT_DOUBLE_EQ(p.depth, 0.8);
  // A wrong tenth of the pixels, all on one side, moves the median within a unit only.
  for (int i = 0; i < 4; ++i) depth.at<uint16_t>(299 + i, 401) = 5000;
  p = grasp_pose(g, depth, test_camera());
  EXPECT_GT(p.depth, 0.8);
  EXPECT_LT(p.depth, 0.8005);
}

TEST(GraspPose, WholeUnitsAreInterpolatedWithinTheMiddleUnit) {
  // 30 of the 49 nearest pixels read 800 mm and 19 read 801: the surface lies between. The median class is
  // [799.5, 800.5), and the middle (the 24.5th) of the 30 values in it lies at 799.5 + 24.5 / 30.
  const Grasp g{400.5, 300.5, 100, 20, 0};
  cv::Mat depth = plane(800);
  int ones = 0;
  for (int dy = -4; dy <= 4; ++dy)
    for (int dx = -4; dx <= 4; ++dx)
      if (dx * dx + dy * dy <= 16 && ones < 19 && (dx + dy) % 2 == 0)
        depth.at<uint16_t>(300 + dy, 400 + dx) = 801, ++ones;
  ASSERT_EQ(ones, 19);
  const GraspPose p = grasp_pose(g, depth, test_camera());
  EXPECT_EQ(p.depth_pixels, 49);
  EXPECT_NEAR(p.depth, (799.5 + 24.5 / 30) / 1000, kTight);
  // Depth in CV_32F is not in whole units: the plain median.
  cv::Mat metres;
  depth.convertTo(metres, CV_32F);
  EXPECT_NEAR(grasp_pose(g, metres, test_camera()).depth, 0.8, kTight);
}

TEST(GraspPose, FloatDepthWithNaNAndInfinity) {
  cv::Mat metres(480, 640, CV_32F, cv::Scalar(0.75f));
  for (int y = 0; y < metres.rows; ++y)
    for (int x = 0; x < metres.cols; ++x) {
      float& d = metres.at<float>(y, x);
      if (x % 4 == 0) d = std::numeric_limits<float>::quiet_NaN();
      if (x % 4 == 1) d = std::numeric_limits<float>::infinity();
      if (x % 4 == 2 && y % 2) d = 0;
    }
  Camera camera = test_camera();
  camera.depth_scale = 1;  // metres
  const GraspPose p = grasp_pose(test_grasp(60), metres, camera);
  ASSERT_TRUE(p.depth_valid);
  EXPECT_NEAR(p.depth, 0.75, 1e-7);  // a float's 0.75 is exact; the tolerance is for the scale
  EXPECT_EQ(p.depth_pixels, 49);
  cv::Mat nan(480, 640, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_FALSE(grasp_pose(test_grasp(60), nan, camera).depth_valid);
}

TEST(GraspPose, RejectsEmptyAndOtherDepthTypes) {
  EXPECT_THROW(grasp_pose(test_grasp(0), cv::Mat(), test_camera()), std::invalid_argument);
  for (int type : {CV_8U, CV_16S, CV_64F, CV_16UC3})
    EXPECT_THROW(grasp_pose(test_grasp(0), cv::Mat(480, 640, type, cv::Scalar::all(1)), test_camera()),
                 std::invalid_argument)
        << type;
}

TEST(GraspPose, TooWideForTheGripper) {
  Camera camera = test_camera();  // the opening is 0.16 m
  EXPECT_FALSE(grasp_pose(test_grasp(0), plane(800), camera).too_wide);
  camera.max_opening = 0.15;
  EXPECT_TRUE(grasp_pose(test_grasp(0), plane(800), camera).too_wide);
  camera.max_opening = 0.2;
  EXPECT_FALSE(grasp_pose(test_grasp(0), plane(800), camera).too_wide);
}

TEST(GraspPose, RobotFrame) {
  // A camera looking down at a table, its x along the robot's -y and its y along the robot's -x, 0.9 m up:
  // x_r = 0.4 - y_c, y_r = 0.1 - x_c, z_r = 0.9 - z_c.
  Camera camera = test_camera();
  camera.camera_to_robot = std::array<double, 16>{0, -1, 0, 0.4, -1, 0, 0, 0.1, 0, 0, -1, 0.9, 0, 0, 0, 1};
  GraspPose p = grasp_pose(test_grasp(0), plane(800), camera);
  ASSERT_TRUE(p.centre_robot && p.closing_axis_robot && p.approach_axis_robot);
  expect_vec(*p.centre_robot, {0.4 - 0.12, 0.1 - 0.128, 0.1});
  expect_vec(*p.closing_axis_robot, {0, -1, 0});
  expect_vec(*p.approach_axis_robot, {0, 0, -1});
  p = grasp_pose(test_grasp(90), plane(800), camera);
  expect_vec(*p.closing_axis_robot, {-1, 0, 0});
  expect_vec(p.centre_camera, {0.128, 0.12, 0.8});  // the camera-frame fields do not change
}

class CameraFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ragrasp_camera_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }

  // The error of loading `text`, which must start with the file's path.
  std::string error_of(const std::string& text) {
    const std::string path = write("camera.yaml", text);
    try {
      load_camera(path);
    } catch (const ConfigError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
      return message;
    }
    return "";
  }

  fs::path dir_;
};

constexpr const char* kIntrinsics = "fx: 600\nfy: 610\ncx: 320\ncy: 240\n";

TEST_F(CameraFile, RoundTripIsExact) {
  Camera c;
  c.fx = 615.3871948242188, c.fy = 1000.0 / 3, c.cx = 0.1 + 0.2, c.cy = 239.5;
  c.depth_scale = 0.000125;
  const double a = rad(30), ca = std::cos(a), sa = std::sin(a);
  c.camera_to_robot = std::array<double, 16>{ca, -sa, 0, 0.41, sa, ca, 0, -0.125, 0, 0, 1, 1.0 / 7, 0, 0, 0, 1};
  c.max_opening = 0.085;
  const std::string path = (dir_ / "camera.yaml").string();
  save_camera(c, path);
  const Camera back = load_camera(path);
  EXPECT_EQ(back.fx, c.fx);
  EXPECT_EQ(back.fy, c.fy);
  EXPECT_EQ(back.cx, c.cx);
  EXPECT_EQ(back.cy, c.cy);
  EXPECT_EQ(back.depth_scale, c.depth_scale);
  EXPECT_EQ(back.camera_to_robot, c.camera_to_robot);
  EXPECT_EQ(back.max_opening, c.max_opening);

  Camera bare;  // without the optional keys
  bare.fx = bare.fy = 390, bare.cx = 320, bare.cy = 240;
  save_camera(bare, path);
  const Camera read = load_camera(path);
  EXPECT_EQ(read.fx, 390);
  EXPECT_EQ(read.depth_scale, 0.001);
  EXPECT_FALSE(read.camera_to_robot);
  EXPECT_FALSE(read.max_opening);
  for (const auto& entry : fs::directory_iterator(dir_))  // written atomically: no temporary file left
    EXPECT_EQ(entry.path().filename(), "camera.yaml");
}

TEST_F(CameraFile, DefaultsForTheOptionalKeys) {
  const Camera c = load_camera(write("camera.yaml", kIntrinsics));
  EXPECT_EQ(c.fx, 600);
  EXPECT_EQ(c.fy, 610);
  EXPECT_EQ(c.cx, 320);
  EXPECT_EQ(c.cy, 240);
  EXPECT_EQ(c.depth_scale, 0.001);
  EXPECT_FALSE(c.camera_to_robot);
  EXPECT_FALSE(c.max_opening);
}

TEST_F(CameraFile, ErrorsNameTheFileAndTheKey) {
  const std::string intrinsics = kIntrinsics;
  const auto has = [](const std::string& message, const std::string& part) {
    return message.find(part) != std::string::npos;
  };
  std::string e = error_of(intrinsics + "fz: 600\n");
  EXPECT_TRUE(has(e,
                  "key 'fz' is not a known key (allowed here: camera_to_robot, cx, cy, depth_scale, fx, fy, "
                  "max_opening)"))
      << e;
  e = error_of("fy: 610\ncx: 320\ncy: 240\n");
  EXPECT_TRUE(has(e, "key 'fx' is missing")) << e;
  e = error_of("fx: 600\nfy: 610\ncx: 320\n");
  EXPECT_TRUE(has(e, "key 'cy' is missing")) << e;
  e = error_of("fx: -600\nfy: 610\ncx: 320\ncy: 240\n");
  EXPECT_TRUE(has(e, "key 'fx' is not allowed: a positive focal length")) << e;
  e = error_of("fx: wide\nfy: 610\ncx: 320\ncy: 240\n");
  EXPECT_TRUE(has(e, "key 'fx' has the wrong type: expected a number")) << e;
  e = error_of(intrinsics + "depth_scale: 0\n");
  EXPECT_TRUE(has(e, "key 'depth_scale' is not allowed")) << e;
  e = error_of(intrinsics + "max_opening: 0\n");
  EXPECT_TRUE(has(e, "key 'max_opening' is not allowed")) << e;
  e = error_of(intrinsics + "fx: 500\n");
  EXPECT_TRUE(has(e, "key 'fx' appears twice")) << e;

  const std::string transform = intrinsics + "camera_to_robot: ";
  e = error_of(transform + "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0]\n");
  EXPECT_TRUE(has(e, "key 'camera_to_robot' is not allowed: 16 finite numbers")) << e;
  e = error_of(transform + "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, .nan, 0, 0, 0, 1]\n");
  EXPECT_TRUE(has(e, "key 'camera_to_robot' is not allowed: 16 finite numbers")) << e;
  e = error_of(transform + "identity\n");
  EXPECT_TRUE(has(e, "key 'camera_to_robot' has the wrong type: expected a list of numbers")) << e;
  e = error_of(transform + "[2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1]\n");  // a scale
  EXPECT_TRUE(has(e, "key 'camera_to_robot' has a rotation part that is not orthonormal")) << e;
  e = error_of(transform + "[1, 0, 0, 0, 0, 1, 0.00001, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");  // 1e-5 off
  EXPECT_TRUE(has(e, "key 'camera_to_robot' has a rotation part that is not orthonormal")) << e;
  e = error_of(transform + "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1]\n");  // a mirror
  EXPECT_TRUE(has(e, "key 'camera_to_robot' has a rotation part that is a reflection")) << e;
  e = error_of(transform + "[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]\n");
  EXPECT_TRUE(has(e, "key 'camera_to_robot' has the last row 0 0 1 1")) << e;
  // Within the tolerance: accepted as written, not made orthonormal.
  const Camera near =
      load_camera(write("ok.yaml", transform + "[1, 0, 0, 0, 0, 1, 0.0000001, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n"));
  ASSERT_TRUE(near.camera_to_robot.has_value());
  EXPECT_EQ((*near.camera_to_robot)[6], 1e-7);
  EXPECT_EQ((*near.camera_to_robot)[5], 1.0);

  const std::string missing = (dir_ / "none.yaml").string();
  try {
    load_camera(missing);
    ADD_FAILURE() << "no error for a missing file";
  } catch (const ConfigError& error) {
    EXPECT_EQ(std::string(error.what()), missing + ": no such camera file");
  }
}

// The noise-free surface at image point (u, v), bilinear between the centres of the four nearest pixels.
double surface_at(const cv::Mat& surface, double u, double v) {
  const double x = u - 0.5, y = v - 0.5;  // pixel (i, j) has its centre at (j + 0.5, i + 0.5)
  const int x0 = std::clamp(static_cast<int>(std::floor(x)), 0, surface.cols - 2);
  const int y0 = std::clamp(static_cast<int>(std::floor(y)), 0, surface.rows - 2);
  const double fx = std::clamp(x - x0, 0.0, 1.0), fy = std::clamp(y - y0, 0.0, 1.0);
  const auto at = [&](int dy, int dx) { return static_cast<double>(surface.at<float>(y0 + dy, x0 + dx)); };
  return (1 - fy) * ((1 - fx) * at(0, 0) + fx * at(0, 1)) + fy * ((1 - fx) * at(1, 0) + fx * at(1, 1));
}

TEST(GraspPoseSynthetic, SceneCameraAndSurface) {
  const SynthScene scene = render_scene(SynthSubset::MultiObject, 0, 7);
  EXPECT_EQ(scene.camera.fx, 390);
  EXPECT_EQ(scene.camera.fy, 390);
  EXPECT_EQ(scene.camera.cx, kSynthWidth / 2.0);
  EXPECT_EQ(scene.camera.cy, kSynthHeight / 2.0);
  EXPECT_EQ(scene.camera.depth_scale, 0.001);
  ASSERT_EQ(scene.surface.type(), CV_32F);
  ASSERT_EQ(scene.surface.size(), scene.depth.size());
  // Where the sensor gives a reading, it is the surface plus zero-mean noise of 0.8 mm + 0.2 % of the depth,
  // rounded to a millimetre.
  double sum = 0, normalised = 0;
  int n = 0;
  for (int y = 0; y < scene.depth.rows; ++y)
    for (int x = 0; x < scene.depth.cols; ++x)
      if (const uint16_t d = scene.depth.at<uint16_t>(y, x)) {
        const double z = scene.surface.at<float>(y, x), r = d - z, sd = 0.8 + 0.002 * z;
        sum += r, normalised += r * r / (sd * sd + 1.0 / 12), ++n;
      }
  EXPECT_GT(n, static_cast<int>(scene.depth.total() * 9 / 10));
  EXPECT_NEAR(sum / n, 0, 0.02);
  EXPECT_NEAR(normalised / n, 1, 0.02);
}

TEST(GraspPoseSynthetic, GeneratorWritesTheCamera) {
  const fs::path root = fs::temp_directory_path() / ("ragrasp_synth_camera_" + std::to_string(::getpid()));
  SynthOptions options;
  options.sss = 1;
  options.threads = 1;
  generate_synthetic_nbmod(root.string(), options);
  const Camera c = load_camera((root / "camera.yaml").string());
  const Camera& s = render_scene(SynthSubset::SingleSimple, 0, options.seed).camera;
  EXPECT_EQ(c.fx, s.fx);
  EXPECT_EQ(c.fy, s.fy);
  EXPECT_EQ(c.cx, s.cx);
  EXPECT_EQ(c.cy, s.cy);
  EXPECT_EQ(c.depth_scale, s.depth_scale);
  EXPECT_FALSE(c.camera_to_robot || c.max_opening);
  fs::remove_all(root);
}

// The acceptance test: the pose from the noisy depth, against the one that the noise-free surface
// at the grasp's centre gives through the same pinhole, within 2 mm and 2 degrees.
TEST(GraspPoseSynthetic, PosesWithin2mmAnd2Degrees) {
  double worst_centre = 0, worst_opening = 0, worst_rotation = 0;
  int labels = 0;
  for (SynthSubset subset : {SynthSubset::SingleSimple, SynthSubset::MultiObject})
    for (uint64_t seed : {1, 2, 3})
      for (int index = 0; index < 3; ++index) {
        const SynthScene scene = render_scene(subset, index, seed);
        const Camera& c = scene.camera;
        for (const Grasp& g : scene.grasps()) {
          SCOPED_TRACE(::testing::Message() << synth_subset_folder(subset) << " seed " << seed << " image " << index
                                            << " grasp at " << g.cx << ", " << g.cy);
          const GraspPose p = grasp_pose(g, scene.depth, c);
          ASSERT_TRUE(p.depth_valid);
          const double z = surface_at(scene.surface, g.cx, g.cy) * c.depth_scale;
          const double centre = std::hypot(p.centre_camera[0] - (g.cx - c.cx) * z / c.fx,
                                           p.centre_camera[1] - (g.cy - c.cy) * z / c.fy, p.centre_camera[2] - z);
          const double opening = std::fabs(p.opening - g.w * z / c.fx);
          const double rotation = angle_distance_deg(p.rotation_deg, g.theta * 180 / kPi);
          EXPECT_LT(centre, 0.002);
          EXPECT_LT(opening, 0.002);
          EXPECT_LT(rotation, 2);
          worst_centre = std::max(worst_centre, centre);
          worst_opening = std::max(worst_opening, opening);
          worst_rotation = std::max(worst_rotation, rotation);
          ++labels;
        }
      }
  EXPECT_GT(labels, 100);
  RecordProperty("labels", labels);
  RecordProperty("worst_centre_mm", std::to_string(worst_centre * 1000));
  RecordProperty("worst_opening_mm", std::to_string(worst_opening * 1000));
  RecordProperty("worst_rotation_deg", std::to_string(worst_rotation));
}

}  // namespace
}  // namespace ragrasp
