#include "ragrasp/core/rotated_iou.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace ragrasp {
namespace {

using Quad = std::array<Point2, 4>;

Point2 minus(Point2 a, Point2 b) { return {a.x - b.x, a.y - b.y}; }
double dot(Point2 a, Point2 b) { return a.x * b.x + a.y * b.y; }
double cross(Point2 a, Point2 b) { return a.x * b.y - a.y * b.x; }
double length(Point2 a) { return std::hypot(a.x, a.y); }

// Inclusive within tol, so that a corner lying on the other rectangle's edge is kept: where edges are
// collinear, such corners are the vertices that the (skipped) parallel edge pairs cannot supply.
bool contains(const Quad& r, Point2 p, double tol) {
  const Point2 u = minus(r[1], r[0]), v = minus(r[3], r[0]), d = minus(p, r[0]);
  const double lu = length(u), lv = length(v);
  const double pu = dot(d, u) / lu, pv = dot(d, v) / lv;  // distances along the two edges
  return pu >= -tol && pu <= lu + tol && pv >= -tol && pv <= lv + tol;
}

// Appends the crossing of segments p1-p2 and q1-q2 when they cross (ends included, within tol).
void add_crossing(Point2 p1, Point2 p2, Point2 q1, Point2 q2, double tol, std::vector<Point2>& out) {
  const Point2 d1 = minus(p2, p1), d2 = minus(q2, q1), r = minus(q1, p1);
  const double l1 = length(d1), l2 = length(d2);
  const double den = cross(d1, d2);
  if (std::fabs(den) <= 1e-14 * l1 * l2) return;  // parallel: a shared stretch ends at corners
  const double t = cross(r, d2) / den, s = cross(r, d1) / den;
  const double tt = tol / l1, ts = tol / l2;
  if (t >= -tt && t <= 1 + tt && s >= -ts && s <= 1 + ts) out.push_back({p1.x + t * d1.x, p1.y + t * d1.y});
}

double area(const Grasp& g) { return std::fabs(g.w * g.h); }

}  // namespace

double intersection_area(const Grasp& a, const Grasp& b) {
  if (area(a) == 0 || area(b) == 0) return 0;
  // A length tolerance far above double rounding at these magnitudes, far below any pixel.
  const double tol = 1e-10 * std::max({std::fabs(a.cx), std::fabs(a.cy), std::fabs(b.cx), std::fabs(b.cy),
                                       std::fabs(a.w), std::fabs(a.h), std::fabs(b.w), std::fabs(b.h)});
  const Quad pa = corners(a), pb = corners(b);

  std::vector<Point2> candidates;
  for (const Point2& p : pa)
    if (contains(pb, p, tol)) candidates.push_back(p);
  for (const Point2& p : pb)
    if (contains(pa, p, tol)) candidates.push_back(p);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) add_crossing(pa[i], pa[(i + 1) % 4], pb[j], pb[(j + 1) % 4], tol, candidates);

  std::vector<Point2> poly;
  for (const Point2& p : candidates) {
    const bool seen = std::any_of(poly.begin(), poly.end(), [&](const Point2& q) {
      return std::fabs(p.x - q.x) <= tol && std::fabs(p.y - q.y) <= tol;
    });
    if (!seen) poly.push_back(p);
  }
  if (poly.size() < 3) return 0;

  // The intersection is convex, so the vertex mean lies inside it and orders the vertices by angle.
  Point2 c;
  for (const Point2& p : poly) c = {c.x + p.x, c.y + p.y};
  c = {c.x / poly.size(), c.y / poly.size()};
  std::sort(poly.begin(), poly.end(), [&](const Point2& p, const Point2& q) {
    return std::atan2(p.y - c.y, p.x - c.x) < std::atan2(q.y - c.y, q.x - c.x);
  });

  double twice = 0;
  for (size_t i = 0; i < poly.size(); ++i) twice += cross(minus(poly[i], c), minus(poly[(i + 1) % poly.size()], c));
  return 0.5 * std::fabs(twice);
}

double rotated_iou(const Grasp& a, const Grasp& b) {
  const double inter = intersection_area(a, b);
  const double uni = area(a) + area(b) - inter;
  return uni > 0 ? inter / uni : 0;
}

}  // namespace ragrasp
