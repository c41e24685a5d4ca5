#include "ragrasp/core/rotated_iou.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace ragrasp {
namespace {

double rad(double degrees) { return degrees * kPi / 180.0; }

// An independent reference: clip one rectangle by the four half-planes of the other
// (Sutherland-Hodgman), then take the shoelace area.
double clipped_area(const Grasp& a, const Grasp& b) {
  std::vector<Point2> poly;
  for (const Point2& p : corners(a)) poly.push_back(p);
  auto clip = corners(b);
  const double signed2 = [&] {
    double s = 0;
    for (int i = 0; i < 4; ++i) s += clip[i].x * clip[(i + 1) % 4].y - clip[(i + 1) % 4].x * clip[i].y;
    return s;
  }();
  if (signed2 < 0) std::swap(clip[1], clip[3]);  // make the clipper counter-clockwise
  for (int e = 0; e < 4 && !poly.empty(); ++e) {
    const Point2 p = clip[e], q = clip[(e + 1) % 4];
    const auto side = [&](Point2 r) { return (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x); };
    std::vector<Point2> out;
    for (size_t i = 0; i < poly.size(); ++i) {
      const Point2 s = poly[i], t = poly[(i + 1) % poly.size()];
      const double ss = side(s), st = side(t);
      if (ss >= 0) out.push_back(s);
      if ((ss >= 0) != (st >= 0)) {
        const double k = ss / (ss - st);
        out.push_back({s.x + k * (t.x - s.x), s.y + k * (t.y - s.y)});
      }
    }
    poly = out;
  }
  double twice = 0;
  for (size_t i = 0; i < poly.size(); ++i)
    twice += poly[i].x * poly[(i + 1) % poly.size()].y - poly[(i + 1) % poly.size()].x * poly[i].y;
  return 0.5 * std::fabs(twice);
}

TEST(RotatedIou, MmcvPairwiseMatrix) {
  const std::vector<Grasp> boxes1{{1, 1, 3, 4, 0.5}, {2, 2, 3, 4, 0.6}, {7, 7, 8, 8, 0.4}};
  const std::vector<Grasp> boxes2{{0, 2, 2, 5, 0.3}, {2, 1, 3, 3, 0.5}, {5, 5, 6, 7, 0.4}};
  const double expected[3][3] = {{0.3708, 0.4351, 0}, {0.1104, 0.4487, 0.0424}, {0, 0, 0.3622}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(rotated_iou(boxes1[i], boxes2[j]), expected[i][j], 1e-4) << i << "," << j;
}

TEST(RotatedIou, Detectron2ZeroDegreeCasesIncludingHalfOverlap) {
  const Grasp unit{0.5, 0.5, 1, 1, 0};
  EXPECT_NEAR(rotated_iou(unit, {0.5, 0.5, 1, 1, 0}), 1.0, 1e-12);
  EXPECT_NEAR(rotated_iou(unit, {0.25, 0.5, 0.5, 1, 0}), 0.5, 1e-12);
  EXPECT_NEAR(rotated_iou(unit, {0.5, 0.25, 1, 0.5, 0}), 0.5, 1e-12);
  EXPECT_NEAR(rotated_iou(unit, {0.25, 0.25, 0.5, 0.5, 0}), 0.25, 1e-12);
  EXPECT_NEAR(rotated_iou(unit, {0.75, 0.75, 0.5, 0.5, 0}), 0.25, 1e-12);
  EXPECT_NEAR(rotated_iou(unit, {1, 1, 1, 1, 0}), 0.25 / (2 - 0.25), 1e-12);
}

TEST(RotatedIou, Detectron2FortyFiveDegrees) {
  const Grasp square{1, 1, 2, 2, 0};
  EXPECT_NEAR(rotated_iou({1, 1, std::sqrt(2.0), std::sqrt(2.0), rad(45)}, square), 0.5, 1e-12);
  EXPECT_NEAR(rotated_iou({1, 1, 2 * std::sqrt(2.0), 2 * std::sqrt(2.0), rad(-45)}, square), 0.5, 1e-12);
}

TEST(RotatedIou, Detectron2Perpendicular) {
  EXPECT_NEAR(rotated_iou({5, 5, 10, 6, rad(55)}, {5, 5, 10, 6, rad(-35)}), 36.0 / 84.0, 1e-12);
}

TEST(RotatedIou, Detectron2LargeCloseBoxesAndPrecision) {
  EXPECT_NEAR(rotated_iou({299.5, 417.370422, 600, 364.259186, rad(27.1828)},
                          {299.5, 417.370422, 600, 364.259155, rad(27.1828)}),
              364.259155 / 364.259186, 1e-12);
  EXPECT_NEAR(rotated_iou({565, 565, 10, 10, 0}, {565, 565, 10, 8.3, 0}), 0.83, 1e-12);
}

// opencv issue 23546: one edge of each rectangle on the same line; OpenCV 4.6 reports about 3500.
TEST(RotatedIou, OpencvIssue23546CollinearEdges) {
  const Grasp a{824.6421183672817, 280.28737007069833, 565.0, 140.0, rad(-177.80506896972656)};
  const Grasp b{567.3310438828003, 270.42527355719545, 275.0, 50.0, rad(92.19493103027344)};
  EXPECT_NEAR(intersection_area(a, b), 7000.0, 1e-6);
  EXPECT_NEAR(intersection_area(b, a), 7000.0, 1e-6);
  EXPECT_NEAR(rotated_iou(a, b), 7000.0 / (565.0 * 140.0 + 275.0 * 50.0 - 7000.0), 1e-12);
}

TEST(RotatedIou, SharedEdgesAtAnyAngle) {
  for (double deg : {0.0, 17.0, 45.0, 90.0, 133.3}) {
    const double t = rad(deg), c = std::cos(t), s = std::sin(t);
    const Grasp a{100, 100, 40, 20, t};
    // Shifted along h by half its height: overlap is 40 x 10, and two edges of each are collinear.
    const Grasp half{100 - 10 * s, 100 + 10 * c, 40, 20, t};
    EXPECT_NEAR(intersection_area(a, half), 400.0, 1e-9) << deg;
    EXPECT_NEAR(rotated_iou(a, half), 400.0 / 1200.0, 1e-12) << deg;
    // A narrower box inside, flush with one w edge: its area exactly.
    const Grasp flush{100 + 10 * c, 100 + 10 * s, 20, 20, t};
    EXPECT_NEAR(intersection_area(a, flush), 400.0, 1e-9) << deg;
    // Touching along a whole edge only: no area.
    const Grasp touching{100 - 20 * s, 100 + 20 * c, 40, 20, t};
    EXPECT_NEAR(intersection_area(a, touching), 0.0, 1e-9) << deg;
  }
}

TEST(RotatedIou, IdenticalBoxesGiveOne) {
  for (const Grasp& g : {Grasp{0, 0, 2, 2, 0}, Grasp{38, 120, 1.3, 20, rad(50)}, Grasp{208, 208, 160, 19, 2.6862}})
    EXPECT_NEAR(rotated_iou(g, g), 1.0, 1e-12);
}

TEST(RotatedIou, DisjointAndDegenerateGiveZero) {
  EXPECT_EQ(rotated_iou({0, 0, 10, 4, 0.3}, {100, 100, 10, 4, 0.3}), 0.0);
  EXPECT_EQ(rotated_iou({0, 0, 10, 4, 0.3}, {0, 30, 10, 4, 1.2}), 0.0);
  EXPECT_EQ(rotated_iou({0, 0, 10, 0, 0.3}, {0, 0, 10, 4, 0.3}), 0.0);
  EXPECT_EQ(rotated_iou({0, 0, 0, 0, 0}, {0, 0, 0, 0, 0}), 0.0);
}

TEST(RotatedIou, ContainedBox) {
  EXPECT_NEAR(rotated_iou({50, 50, 100, 60, 0.7}, {50, 50, 10, 6, 1.9}), 60.0 / 6000.0, 1e-12);
}

TEST(RotatedIou, MatchesIndependentClippingAndIsSymmetric) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(150, 250), side(5, 120), angle(0, kPi);
  std::uniform_int_distribution<int> coin(0, 3);
  for (int k = 0; k < 2000; ++k) {
    const Grasp a{pos(rng), pos(rng), side(rng), side(rng), angle(rng)};
    Grasp b{pos(rng), pos(rng), side(rng), side(rng), angle(rng)};
    if (coin(rng) == 0) b.theta = a.theta;            // parallel edges, as same-angle anchors give
    if (coin(rng) == 0) b.theta = a.theta + kPi / 2;  // perpendicular
    const double area = intersection_area(a, b);
    EXPECT_NEAR(area, clipped_area(a, b), 1e-7 * (1 + area)) << k;
    EXPECT_NEAR(rotated_iou(a, b), rotated_iou(b, a), 1e-12) << k;
    EXPECT_GE(rotated_iou(a, b), 0.0);
    EXPECT_LE(rotated_iou(a, b), 1.0 + 1e-12);
  }
}

}  // namespace
}  // namespace ragrasp
