// Rotated NMS: which grasps suppress which, the thresholds, the order of the result and its limits.
#include "ragrasp/core/grasp_nms.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "ragrasp/core/rotated_iou.h"
#include "test_support.h"

namespace ragrasp {
namespace {

const Grasp kBox{200, 200, 100, 30, 0};
const Grasp kSquare{200, 200, 100, 100, 0};

using test::moved;
using test::rad;
using test::turned;

// Greedy NMS exactly as the header states it, with the polygon IoU for every pair.
std::vector<int> reference_nms(const std::vector<ScoredGrasp>& c, const NmsOptions& options) {
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(c.size()); ++i)
    if (c[i].confidence >= options.min_confidence) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return c[a].confidence > c[b].confidence; });
  std::vector<int> kept;
  for (int i : order) {
    if (options.max_grasps > 0 && static_cast<int>(kept.size()) == options.max_grasps) break;
    bool suppressed = false;
    for (int k : kept)
      suppressed = suppressed || (angle_distance_deg(c[k].grasp.theta * 180 / kPi, c[i].grasp.theta * 180 / kPi) <=
                                      options.angle_deg &&
                                  rotated_iou(c[k].grasp, c[i].grasp) >= options.iou);
    if (!suppressed) kept.push_back(i);
  }
  return kept;
}

using Indices = std::vector<int>;

TEST(GraspNms, OverlappingSameAngleBoxTheLessConfidentGoes) {
  // Shifted by 10 along w: IoU 90 / 110 = 0.82.
  ASSERT_NEAR(rotated_iou(kBox, moved(kBox, 10, 0)), 90.0 / 110.0, 1e-12);
  EXPECT_EQ(rotated_nms({{kBox, 0.9}, {moved(kBox, 10, 0), 0.8}}, {}), (Indices{0}));
  EXPECT_EQ(rotated_nms({{kBox, 0.8}, {moved(kBox, 10, 0), 0.9}}, {}), (Indices{1}));
}

TEST(GraspNms, ARightAngleAcrossTheSameSpotIsAnotherGrasp) {
  // The square turned by 90 degrees covers itself (IoU 1) but grasps across the other way.
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {turned(kSquare, 90), 0.8}}, {}), (Indices{0, 1}));
  // Turned by 180 degrees it is the same grasp.
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {turned(kSquare, 180), 0.8}}, {}), (Indices{0}));
  // The angle bound is inclusive; turned squares keep an IoU above 0.7.
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {turned(kSquare, 30), 0.8}}, {}), (Indices{0}));
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {turned(kSquare, 31), 0.8}}, {}), (Indices{0, 1}));
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {turned(kSquare, -30), 0.8}}, {}), (Indices{0}));
}

TEST(GraspNms, IouBoundIsInclusive) {
  // Squares shifted by d along x: IoU (100 - d) / (100 + d); d = 100 * 7 / 13 gives 0.3.
  const Grasp at_bound = moved(kSquare, 100.0 * 7.0 / 13.0, 0);
  NmsOptions options;
  options.iou = rotated_iou(kSquare, at_bound);
  ASSERT_NEAR(options.iou, 0.3, 1e-12);
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {at_bound, 0.8}}, options), (Indices{0}));
  options.iou = std::nextafter(options.iou, 1.0);
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {at_bound, 0.8}}, options), (Indices{0, 1}));
}

TEST(GraspNms, IdenticalBoxesKeepTheFirstOnATie) {
  EXPECT_EQ(rotated_nms({{kBox, 0.5}, {kBox, 0.5}, {kBox, 0.5}}, {}), (Indices{0}));
  EXPECT_EQ(rotated_nms({{kBox, 0.5}, {kBox, 0.7}, {kBox, 0.7}}, {}), (Indices{1}));
}

TEST(GraspNms, DisjointBoxesAllStayMostConfidentFirst) {
  const std::vector<ScoredGrasp> c{
      {kBox, 0.2}, {moved(kBox, 0, 100), 0.9}, {moved(kBox, 300, 0), 0.5}, {moved(kBox, 0, 200), 0.5}};
  EXPECT_EQ(rotated_nms(c, {}), (Indices{1, 2, 3, 0}));
  EXPECT_TRUE(rotated_nms({}, {}).empty());
}

TEST(GraspNms, SuppressionIsByKeptGraspsOnly) {
  // b overlaps a and c, which do not overlap each other: a suppresses b, so b cannot suppress c.
  const Grasp a = kBox, b = moved(kBox, 40, 0), c = moved(kBox, 80, 0);
  ASSERT_GE(rotated_iou(a, b), 0.3);
  ASSERT_GE(rotated_iou(b, c), 0.3);
  ASSERT_LT(rotated_iou(a, c), 0.3);
  EXPECT_EQ(rotated_nms({{a, 0.9}, {b, 0.8}, {c, 0.7}}, {}), (Indices{0, 2}));
}

TEST(GraspNms, MinConfidenceDropsFirstAndNanIsDropped) {
  const std::vector<ScoredGrasp> c{
      {kBox, 0.4}, {moved(kBox, 10, 0), 0.6}, {moved(kBox, 0, 100), std::nan("")}, {moved(kBox, 0, 200), 0.5}};
  NmsOptions options;
  options.min_confidence = 0.5;  // inclusive: 0.5 stays
  EXPECT_EQ(rotated_nms(c, options), (Indices{1, 3}));
  // Without the threshold the dropped box 0 is suppressed by box 1 all the same; NaN never stays.
  EXPECT_EQ(rotated_nms(c, {}), (Indices{1, 3}));
  options.min_confidence = 0.7;
  EXPECT_TRUE(rotated_nms(c, options).empty());
}

TEST(GraspNms, MaxGraspsCountsOnlyKeptOnes) {
  const std::vector<ScoredGrasp> c{
      {kBox, 0.9}, {moved(kBox, 5, 0), 0.8}, {moved(kBox, 0, 100), 0.7}, {moved(kBox, 0, 200), 0.6}};
  NmsOptions options;
  options.max_grasps = 2;
  EXPECT_EQ(rotated_nms(c, options), (Indices{0, 2}));
  options.max_grasps = 1;
  EXPECT_EQ(rotated_nms(c, options), (Indices{0}));
  options.max_grasps = 0;
  EXPECT_EQ(rotated_nms(c, options), (Indices{0, 2, 3}));
  options.max_grasps = -1;
  EXPECT_THROW(rotated_nms(c, options), std::invalid_argument);
}

TEST(GraspNms, CornersThatBarelyMeetStillOverlap) {
  // Squares whose corners overlap by 1 x 1 pixel, their centres 140 pixels apart against half-diagonals
  // of 70.7: the quick test for rectangles too far apart to meet must let them through.
  NmsOptions options;
  options.iou = 1e-6;
  const Grasp corner = moved(kSquare, 99, 99);
  ASSERT_NEAR(rotated_iou(kSquare, corner), 1.0 / 19999.0, 1e-12);
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {corner, 0.8}}, options), (Indices{0}));
  EXPECT_EQ(rotated_nms({{kSquare, 0.9}, {moved(kSquare, 101, 101), 0.8}}, options), (Indices{0, 1}));
  // Thin boxes end to end along a diagonal: a 2-pixel overlap of 100 x 10 boxes.
  const Grasp thin{200, 200, 100, 10, rad(45)};
  const Grasp next = moved(thin, 98 * std::cos(rad(45)), 98 * std::sin(rad(45)));
  ASSERT_NEAR(rotated_iou(thin, next), 20.0 / 1980.0, 1e-9);
  EXPECT_EQ(rotated_nms({{thin, 0.9}, {next, 0.8}}, options), (Indices{0}));
}

TEST(GraspNms, AgreesWithThePairwisePolygonIouOnCrowds) {
  // Boxes near and far from each other: the cheap distance test must never change a decision, not at a
  // threshold where any overlap suppresses, nor at iou 0, where boxes that do not meet suppress each other too.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(0, 600), w(20, 120), h(5, 40), angle(0, kPi), conf(0, 1);
  std::vector<ScoredGrasp> c;
  for (int i = 0; i < 400; ++i) c.push_back({{pos(rng), pos(rng), w(rng), h(rng), angle(rng)}, conf(rng)});
  for (double iou : {0.0, 1e-9, 0.1, 0.3, 0.6})
    for (double angle_deg : {10.0, 30.0, 90.0}) {
      NmsOptions options;
      options.iou = iou;
      options.angle_deg = angle_deg;
      EXPECT_EQ(rotated_nms(c, options), reference_nms(c, options)) << "iou " << iou << ", angle " << angle_deg;
    }
}

}  // namespace
}  // namespace ragrasp
