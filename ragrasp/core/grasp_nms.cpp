#include "ragrasp/core/grasp_nms.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "ragrasp/core/rotated_iou.h"

namespace ragrasp {
namespace {

// What the comparisons need of a candidate, worked out once rather than once per pair.
struct Prepared {
  Grasp grasp;
  double theta_deg;
  double radius;  // half the diagonal: no point of the rectangle is farther from its centre
};

Prepared prepare(const Grasp& g) { return {g, degrees(g.theta), 0.5 * std::hypot(g.w, g.h)}; }

// Rectangles whose circumscribed circles are apart do not meet: their IoU is 0 without the polygon.
double iou(const Prepared& a, const Prepared& b) {
  const double dx = a.grasp.cx - b.grasp.cx, dy = a.grasp.cy - b.grasp.cy, reach = a.radius + b.radius;
  if (dx * dx + dy * dy > reach * reach) return 0;
  return rotated_iou(a.grasp, b.grasp);
}

bool suppresses(const Prepared& kept, const Prepared& candidate, const NmsOptions& options) {
  return angle_distance_deg(kept.theta_deg, candidate.theta_deg) <= options.angle_deg &&
         iou(kept, candidate) >= options.iou;
}

}  // namespace

std::vector<int> rotated_nms(const std::vector<ScoredGrasp>& candidates, const NmsOptions& options) {
  if (options.max_grasps < 0)
    throw std::invalid_argument(
        fmt::format("rotated_nms: max_grasps is {}, not 0 (no limit) or a positive count", options.max_grasps));
  std::vector<int> order;
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i)
    if (candidates[i].confidence >= options.min_confidence) order.push_back(i);  // false for NaN: dropped
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return candidates[a].confidence > candidates[b].confidence; });

  std::vector<int> kept;
  std::vector<Prepared> kept_prepared;
  for (int i : order) {
    if (options.max_grasps > 0 && static_cast<int>(kept.size()) == options.max_grasps) break;
    const Prepared candidate = prepare(candidates[i].grasp);
    const bool suppressed = std::any_of(kept_prepared.begin(), kept_prepared.end(),
                                        [&](const Prepared& k) { return suppresses(k, candidate, options); });
    if (suppressed) continue;
    kept.push_back(i);
    kept_prepared.push_back(candidate);
  }
  return kept;
}

}  // namespace ragrasp
