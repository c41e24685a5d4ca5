#pragma once
// Rotated non-maximum suppression (docs/deployment.md, "At the robot"): the grasps a robot may choose from, most
// confident first, none a near-copy of a better one. Two grasps are copies when their rotated IoU (the exact polygon
// IoU of the metric, ragrasp/core/rotated_iou.h) reaches `iou` and their angles differ by at most
// `angle_deg` modulo 180: a grasp across the same spot at a right angle is a different grasp and stays.
#include <vector>

#include "ragrasp/core/grasp.h"

namespace ragrasp {

struct ScoredGrasp {
  Grasp grasp;
  double confidence = 0;
};

struct NmsOptions {
  double iou = 0.3;           // suppress at rotated IoU >= iou ...
  double angle_deg = 30.0;    // ... and an angle difference <= angle_deg
  double min_confidence = 0;  // candidates below it are dropped first
  int max_grasps = 0;         // keep at most this many (0: all that survive)
};

// Greedy NMS: candidates below min_confidence are dropped, and so are those whose confidence is NaN; the
// rest are stably sorted by confidence, most confident first (ties by index), and each is kept unless
// a kept one suppresses it, until max_grasps are kept. Returns the indices into `candidates` of the grasps
// kept, most confident first. Throws std::invalid_argument when max_grasps is negative.
std::vector<int> rotated_nms(const std::vector<ScoredGrasp>& candidates, const NmsOptions& options);

}  // namespace ragrasp
