// Readers of the Jacquard and preprocessed Cornell samples (tests/data/realdata), their angle
// conventions measured on the images, and the export to a raw NBMOD tree that prepare reads.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <set>

#include <opencv2/imgcodecs.hpp>

#include "datasets/label_io.h"
#include "datasets/letterbox.h"
#include "datasets/nbmod_reader.h"
#include "datasets/prepare.h"
#include "datasets/realdata_reader.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

const std::string kData = std::string(RAGRASP_TEST_DATA) + "/realdata";
const std::string kJacquard = kData + "/jacquard";
const std::string kCornell = kData + "/cornell_preprocessed224";
const std::string kObject = "2206259551e94d263321831d2245cf06";

// The share of opening ends (centre +- w/2 along theta, or along the mirrored angle) that satisfy `off`.
template <typename Off>
double ends_off(const std::vector<Grasp>& grasps, Off off, bool mirrored) {
  int hits = 0;
  for (const Grasp& g : grasps) {
    const double t = mirrored ? -g.theta : g.theta;
    for (double side : {-1.0, 1.0})
      hits += off(g.cx + side * 0.5 * g.w * std::cos(t), g.cy + side * 0.5 * g.w * std::sin(t));
  }
  return hits / (2.0 * grasps.size());
}

TEST(RealData, JacquardLinesParse) {
  const std::vector<Grasp> grasps = read_jacquard_grasps(kJacquard + "/" + kObject + "/0_" + kObject + "_grasps.txt");
  ASSERT_EQ(grasps.size(), 166u);
  // The line SOURCE.md quotes: 774.60698;782.91826;52.1016;22.5;27.4022
  EXPECT_DOUBLE_EQ(grasps[0].cx, 774.60698);
  EXPECT_DOUBLE_EQ(grasps[0].cy, 782.91826);
  EXPECT_DOUBLE_EQ(grasps[0].w, 22.5);
  EXPECT_DOUBLE_EQ(grasps[0].h, 27.4022);
  EXPECT_NEAR(grasps[0].theta, 52.1016 * kPi / 180, 1e-12);
  for (const Grasp& g : grasps) {
    EXPECT_GE(g.theta, 0);
    EXPECT_LT(g.theta, kPi);
  }
}

// The sample of `scan` whose stem is `stem`.
const NbmodSample& sample(const NbmodScan& scan, const std::string& stem) {
  for (const NbmodSample& s : scan.samples)
    if (s.stem == stem) return s;
  throw std::runtime_error("no sample " + stem);
}

TEST(RealData, JacquardAngleIsClockwiseOnScreen) {
  const NbmodScan scan = scan_grasp_set(kJacquard, GraspSetFormat::kJacquard, BadDataPolicy::refuse);
  ASSERT_EQ(scan.samples.size(), 7u);  // 1 + 3 objects x 2 views
  const NbmodSample& s = sample(scan, "0_" + kObject);
  EXPECT_FALSE(s.depth_path.empty());
  EXPECT_EQ(s.object, kObject);
  EXPECT_EQ(s.subset, "jacquard");
  EXPECT_EQ(s.image_size.width, 1024);
  const cv::Mat mask = cv::imread(kJacquard + "/" + kObject + "/0_" + kObject + "_mask.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(mask.empty());
  const auto off_object = [&](double x, double y) {
    const int c = static_cast<int>(x), r = static_cast<int>(y);
    return c < 0 || r < 0 || c >= mask.cols || r >= mask.rows || mask.at<uchar>(r, c) == 0;
  };
  // A parallel gripper closes from outside the object: the ends of the opening lie off it.
  EXPECT_GT(ends_off(s.grasps, off_object, false), 0.95);
  EXPECT_LT(ends_off(s.grasps, off_object, true), 0.5);
}

TEST(RealData, CornellLinesParse) {
  const std::vector<Grasp> grasps = read_cornell_preprocessed(kCornell + "/Annotations/pcd0100r_preprocessed_1.txt");
  ASSERT_EQ(grasps.size(), 4u);
  // "3 144.099695 85.204659 183.415088 103.458426": class 3 is -70 degrees counter-clockwise, i.e. 70 clockwise.
  EXPECT_DOUBLE_EQ(grasps[0].cx, 0.5 * (144.099695 + 183.415088));
  EXPECT_DOUBLE_EQ(grasps[0].cy, 0.5 * (85.204659 + 103.458426));
  EXPECT_DOUBLE_EQ(grasps[0].w, 183.415088 - 144.099695);
  EXPECT_DOUBLE_EQ(grasps[0].h, 103.458426 - 85.204659);
  EXPECT_NEAR(grasps[0].theta, 70 * kPi / 180, 1e-12);
}

TEST(RealData, CornellAngleIsCounterClockwiseOnScreen) {
  // Two of the 40 crops hold a rectangle centred outside the crop (the preprocessing rotated it out): reported,
  // and left out as NBMOD samples with such a label are.
  const NbmodScan scan = scan_grasp_set(kCornell, GraspSetFormat::kCornell, BadDataPolicy::skip);
  ASSERT_EQ(scan.samples.size(), 38u);
  EXPECT_EQ(scan.report.skipped, 2u);
  EXPECT_NE(scan.report.format().find("pcd0113r_preprocessed_1.txt: object 3: centre (-4.112545000000001, 56.140298) "
                                      "outside the 224x224 image"),
            std::string::npos)
      << scan.report.format();
  EXPECT_EQ(sample(scan, "pcd0107r_preprocessed_1").object, "pcd0107");  // no z.txt: the source image
  // Dark objects on a light board: the ends of a correct opening lie on the board (the two overlaid by eye).
  const std::vector<NbmodSample> samples = {sample(scan, "pcd0100r_preprocessed_1"),
                                            sample(scan, "pcd0107r_preprocessed_1")};
  double right = 0, mirrored = 0;
  for (const NbmodSample& s : samples) {
    const cv::Mat grey = cv::imread(s.image_path, cv::IMREAD_GRAYSCALE);
    const auto on_board = [&](double x, double y) {
      const int c = static_cast<int>(x), r = static_cast<int>(y);
      return c >= 0 && r >= 0 && c < grey.cols && r < grey.rows && grey.at<uchar>(r, c) >= 170;
    };
    right += ends_off(s.grasps, on_board, false) / samples.size();
    mirrored += ends_off(s.grasps, on_board, true) / samples.size();
  }
  EXPECT_GT(right, 0.9);
  EXPECT_LT(mirrored, 0.7);
}

TEST(RealData, BadLinesAreRefusedWithFileAndLine) {
  test::TempDir dir("realdata_bad");
  test::write_text(dir / "g.txt", "1;2;3;4;5\r\n1;2;x;4;5\r\n");
  try {
    read_jacquard_grasps(dir / "g.txt");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("g.txt: line 2"), std::string::npos) << e.what();
  }
  test::write_text(dir / "c.txt", "0 1 2 3 4\n");
  EXPECT_THROW(read_cornell_preprocessed(dir / "c.txt"), std::runtime_error);
  test::write_text(dir / "d.txt", "3 1 2 3\n");
  EXPECT_THROW(read_cornell_preprocessed(dir / "d.txt"), std::runtime_error);
  EXPECT_THROW(read_jacquard_grasps(dir / "missing.txt"), std::runtime_error);
}

// prepare --format jacquard: letterboxed labels (scale, the h > w swap) and depth, the object of every image.
TEST(RealData, JacquardPreparesWithItsObjects) {
  test::TempDir out("realdata_out");
  PrepareOptions prepare;
  prepare.format = GraspSetFormat::kJacquard;
  prepare.test_per_subset = 0;
  prepare.validation_share = 0;  // every image a training image
  prepare.policy = BadDataPolicy::refuse;
  prepare_dataset(kJacquard, out.str(), prepare);
  const PreparedDataset set = load_prepared(out.str());
  ASSERT_EQ(set.train.size(), 7u);
  EXPECT_EQ(set.info.format, "jacquard");
  const PreparedSample* quoted = nullptr;
  std::set<std::string> objects;
  for (const PreparedSample& s : set.train) {
    objects.insert(s.object);
    if (s.stem == "0_" + kObject) quoted = &s;
  }
  EXPECT_EQ(objects.size(), 4u);
  ASSERT_NE(quoted, nullptr);
  EXPECT_EQ(quoted->object, kObject);
  const Grasp model = quoted->grasps[0];
  const double s = 416.0 / 1024.0;
  EXPECT_NEAR(model.cx, 774.60698 * s, 1e-9);
  EXPECT_NEAR(model.w, 27.4022 * s, 1e-9);  // h > w: swapped
  EXPECT_NEAR(model.theta, wrap_pi(52.1016 * kPi / 180 + kPi / 2), 1e-9);
  const cv::Mat depth = cv::imread(quoted->depth_path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth.type(), CV_32FC1);
  EXPECT_EQ(depth.size(), cv::Size(416, 416));
}

// The corners of a prepared label, against the corners worked out by hand from the raw line: the rectangle
// lands where the raw one is, in the prepared image's pixels, with the angle turning clockwise on screen.
void expect_same_corners(const Grasp& prepared, const std::array<Point2, 4>& want) {
  std::array<Point2, 4> got = corners(prepared);
  for (const Point2& w : want) {
    double nearest = 1e9;
    for (const Point2& g : got) nearest = std::min(nearest, std::hypot(g.x - w.x, g.y - w.y));
    EXPECT_LT(nearest, 1e-6) << "corner (" << w.x << ", " << w.y << ")";
  }
}

// centre +- (w/2) along theta (clockwise on screen, y down) +- (h/2) across it, times `scale`.
std::array<Point2, 4> hand_corners(double cx, double cy, double w, double h, double theta_deg, double scale) {
  const double t = theta_deg * kPi / 180, c = std::cos(t), sn = std::sin(t);
  std::array<Point2, 4> out;
  int i = 0;
  for (double a : {-0.5, 0.5})
    for (double b : {-0.5, 0.5})
      out[i++] = {scale * (cx + a * w * c - b * h * sn), scale * (cy + a * w * sn + b * h * c)};
  return out;
}

TEST(RealData, PreparedLabelsLandOnTheirKnownCorners) {
  test::TempDir jacquard("realdata_corners_j"), cornell("realdata_corners_c");
  PrepareOptions prepare;
  prepare.test_per_subset = 0;
  prepare.validation_share = 0;  // every image a training image
  prepare.policy = BadDataPolicy::refuse;
  prepare.format = GraspSetFormat::kJacquard;
  prepare_dataset(kJacquard, jacquard.str(), prepare);
  prepare.format = GraspSetFormat::kCornell;
  prepare.policy = BadDataPolicy::skip;
  prepare_dataset(kCornell, cornell.str(), prepare);
  const auto find = [](const PreparedDataset& set, const std::string& stem) {
    for (const PreparedSample& s : set.train)
      if (s.stem == stem) return s;
    throw std::runtime_error(stem);
  };
  // Jacquard "774.60698;782.91826;52.1016;22.5;27.4022": opening 22.5 along 52.1 deg, at 416 / 1024.
  expect_same_corners(find(load_prepared(jacquard.str()), "0_" + kObject).grasps[0],
                      hand_corners(774.60698, 782.91826, 22.5, 27.4022, 52.1016, 416.0 / 1024));
  // Cornell "3 144.099695 85.204659 183.415088 103.458426": class 3 is 70 deg clockwise, at 416 / 224.
  expect_same_corners(find(load_prepared(cornell.str()), "pcd0100r_preprocessed_1").grasps[0],
                      hand_corners(0.5 * (144.099695 + 183.415088), 0.5 * (85.204659 + 103.458426),
                                   183.415088 - 144.099695, 103.458426 - 85.204659, 70, 416.0 / 224));
  // And on the prepared Jacquard images, the grasp centres lie on the object, as on the raw ones.
  const PreparedDataset set = load_prepared(jacquard.str());
  for (const PreparedSample& s : set.train) {
    const std::string object_mask = kJacquard + "/" + s.object + "/" + s.stem + "_mask.png";
    const cv::Mat mask =
        letterbox_image(cv::imread(object_mask, cv::IMREAD_GRAYSCALE), square_input(416), cv::INTER_NEAREST_EXACT);
    int on = 0;
    for (const Grasp& g : s.grasps) on += mask.at<uchar>(static_cast<int>(g.cy), static_cast<int>(g.cx)) > 0;
    EXPECT_GT(on, 0.7 * s.grasps.size()) << s.stem;
  }
}

// Cornell's own layout: pcdXXXXr.png with its four-corner pcdXXXXcpos.txt, objects from z.txt.
TEST(RealData, CornellCposAndObjects) {
  test::TempDir dir("realdata_cornell");
  test::write_text(dir / "cpos.txt", "100 100\n140 100\n140 120\n100 120\n0 0\n30 30\n20 40\n-10 10\n");
  const std::vector<Grasp> grasps = read_cornell_cpos(dir / "cpos.txt");
  ASSERT_EQ(grasps.size(), 2u);
  EXPECT_DOUBLE_EQ(grasps[0].cx, 120);
  EXPECT_DOUBLE_EQ(grasps[0].cy, 110);
  EXPECT_DOUBLE_EQ(grasps[0].w, 40);
  EXPECT_DOUBLE_EQ(grasps[0].h, 20);
  EXPECT_DOUBLE_EQ(grasps[0].theta, 0);
  EXPECT_NEAR(grasps[1].theta, kPi / 4, 1e-12);  // (0, 0) -> (30, 30): down-right, clockwise on screen
  EXPECT_NEAR(grasps[1].w, std::sqrt(1800.0), 1e-12);
  test::write_text(dir / "nan.txt", "1 1\n5 1\nNaN NaN\n1 3\n");
  try {
    read_cornell_cpos(dir / "nan.txt");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nan.txt: line 3"), std::string::npos) << e.what();
  }
  test::write_text(dir / "short.txt", "1 1\n5 1\n5 3\n");
  EXPECT_THROW(read_cornell_cpos(dir / "short.txt"), std::runtime_error);

  // A tree: two images of one object (z.txt), one of an unnamed one, one with a NaN rectangle.
  const std::string root = dir / "tree";
  std::filesystem::create_directories(root + "/01");
  for (const char* n : {"0100", "0101", "0102", "0103"}) {
    cv::imwrite(root + "/01/pcd" + n + "r.png", cv::Mat(120, 160, CV_8UC3, cv::Scalar(200, 200, 200)));
    test::write_text(root + "/01/pcd" + n + "cpos.txt",
                     std::string(n) == "0103" ? "10 10\n50 10\nnan 30\n10 30\n" : "10 10\n50 10\n50 30\n10 30\n");
  }
  test::write_text(root + "/z.txt", "100 7 banana\n101 7 banana\n");
  EXPECT_EQ(detect_format(root), GraspSetFormat::kCornell);
  const NbmodScan scan = scan_grasp_set(root, GraspSetFormat::kCornell);
  ASSERT_EQ(scan.samples.size(), 3u);
  EXPECT_EQ(scan.samples[0].object, "7");
  EXPECT_EQ(scan.samples[1].object, "7");
  EXPECT_EQ(scan.samples[2].object, "pcd0102");
  EXPECT_DOUBLE_EQ(scan.samples[0].grasps[0].cx, 30);
  ASSERT_EQ(scan.report.issues.size(), 1u);
  EXPECT_NE(scan.report.issues[0].file.find("pcd0103cpos.txt"), std::string::npos);
  EXPECT_NE(scan.report.issues[0].problem.find("line 3"), std::string::npos) << scan.report.issues[0].problem;
  EXPECT_EQ(scan.report.skipped, 1u);
  EXPECT_THROW(scan_grasp_set(root, GraspSetFormat::kCornell, BadDataPolicy::refuse), std::runtime_error);
}

// A depth file is checked as NBMOD's are: one that does not decode, or of another size than its image, is a
// problem of that file, and its sample is skipped (or the tree refused).
TEST(RealData, CornellDepthThatDoesNotFitIsReported) {
  test::TempDir dir("realdata_depth");
  const std::string folder = dir / "tree/01";
  std::filesystem::create_directories(folder);
  for (const char* n : {"0100", "0101", "0102"}) {
    cv::imwrite(folder + "/pcd" + n + "r.png", cv::Mat(120, 160, CV_8UC3, cv::Scalar(200, 200, 200)));
    test::write_text(folder + "/pcd" + n + "cpos.txt", "10 10\n50 10\n50 30\n10 30\n");
  }
  ASSERT_TRUE(cv::imwrite(folder + "/pcd0100d.tiff", cv::Mat(120, 160, CV_32FC1, cv::Scalar(0.5))));
  test::write_text(folder + "/pcd0101d.tiff", "not a tiff");
  ASSERT_TRUE(cv::imwrite(folder + "/pcd0102d.tiff", cv::Mat(60, 80, CV_32FC1, cv::Scalar(0.5))));
  const NbmodScan scan = scan_grasp_set(dir / "tree", GraspSetFormat::kCornell);
  ASSERT_EQ(scan.samples.size(), 1u);
  EXPECT_EQ(scan.samples[0].stem, "pcd0100r");
  EXPECT_EQ(scan.report.skipped, 2u);
  ASSERT_EQ(scan.report.issues.size(), 2u) << scan.report.format();
  EXPECT_NE(scan.report.issues[0].file.find("pcd0101d.tiff"), std::string::npos);
  EXPECT_NE(scan.report.issues[0].problem.find("depth image does not decode"), std::string::npos);
  EXPECT_NE(scan.report.issues[1].file.find("pcd0102d.tiff"), std::string::npos);
  EXPECT_EQ(scan.report.issues[1].problem, "depth is 80x60, the image 160x120");
  EXPECT_THROW(scan_grasp_set(dir / "tree", GraspSetFormat::kCornell, BadDataPolicy::refuse), std::runtime_error);
}

TEST(RealData, FormatsAreDetected) {
  EXPECT_EQ(detect_format(kJacquard), GraspSetFormat::kJacquard);
  EXPECT_EQ(detect_format(kCornell), GraspSetFormat::kCornell);
  test::TempDir nbmod("realdata_detect_nbmod"), empty("realdata_detect_empty");
  std::filesystem::create_directories(nbmod / "img");
  std::filesystem::create_directories(nbmod / "label");
  EXPECT_EQ(detect_format(nbmod.str()), GraspSetFormat::kNbmod);
  try {
    detect_format(empty.str());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("give --format"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ragrasp
