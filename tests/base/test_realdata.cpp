// Readers of the Jacquard and preprocessed Cornell samples (tests/data/realdata), their angle
// conventions measured on the images, and the export to a raw NBMOD tree that prepare reads.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "datasets/label_io.h"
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

TEST(RealData, JacquardAngleIsClockwiseOnScreen) {
  const std::vector<RealSample> samples = scan_jacquard(kJacquard);
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_EQ(samples[0].stem, "0_" + kObject);
  EXPECT_FALSE(samples[0].depth_path.empty());
  const cv::Mat mask = cv::imread(kJacquard + "/" + kObject + "/0_" + kObject + "_mask.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(mask.empty());
  const auto off_object = [&](double x, double y) {
    const int c = static_cast<int>(x), r = static_cast<int>(y);
    return c < 0 || r < 0 || c >= mask.cols || r >= mask.rows || mask.at<uchar>(r, c) == 0;
  };
  // A parallel gripper closes from outside the object: the ends of the opening lie off it.
  EXPECT_GT(ends_off(samples[0].grasps, off_object, false), 0.95);
  EXPECT_LT(ends_off(samples[0].grasps, off_object, true), 0.5);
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
  const std::vector<RealSample> samples = scan_cornell_preprocessed(kCornell);
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[1].stem, "pcd0107r_preprocessed_1");
  // Dark objects on a light board: the ends of a correct opening lie on the board.
  double right = 0, mirrored = 0;
  for (const RealSample& s : samples) {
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

TEST(RealData, JacquardExportsToAnNbmodTreeThatPrepareReads) {
  test::TempDir raw("realdata_raw"), out("realdata_out");
  const std::vector<RealSample> samples = scan_jacquard(kJacquard);
  export_as_nbmod(samples, raw.str(), "single-simple");
  NbmodReaderOptions options;
  options.subsets = {"single-simple"};
  options.depth_pattern = "depth/{subset}/{stem_without_r}d.tiff";
  options.policy = BadDataPolicy::refuse;
  const NbmodScan scan = scan_nbmod(raw.str(), options);
  ASSERT_EQ(scan.samples.size(), 1u);
  EXPECT_EQ(scan.samples[0].image_size.width, 1024);
  EXPECT_FALSE(scan.samples[0].depth_path.empty());
  ASSERT_EQ(scan.samples[0].grasps.size(), samples[0].grasps.size());
  EXPECT_DOUBLE_EQ(scan.samples[0].grasps[5].theta, samples[0].grasps[5].theta);

  PrepareOptions prepare;
  prepare.subsets = {"single-simple"};
  prepare.test_per_subset = 0;
  prepare.depth_pattern = options.depth_pattern;
  prepare.policy = BadDataPolicy::refuse;
  prepare_dataset(raw.str(), out.str(), prepare);
  const PreparedDataset set = load_prepared(out.str());
  ASSERT_EQ(set.train.size(), 1u);
  const Grasp model = set.train[0].grasps[0];
  const double s = 416.0 / 1024.0;
  EXPECT_NEAR(model.cx, 774.60698 * s, 1e-9);
  EXPECT_NEAR(model.w, 27.4022 * s, 1e-9);  // h > w: swapped
  EXPECT_NEAR(model.theta, wrap_pi(52.1016 * kPi / 180 + kPi / 2), 1e-9);
  const cv::Mat depth = cv::imread(set.train[0].depth_path, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(depth.type(), CV_32FC1);
  EXPECT_EQ(depth.size(), cv::Size(416, 416));
}

}  // namespace
}  // namespace ragrasp
