#pragma once
// Multi-object scenes (NBMOD's MOS subset; docs/deployment.md, "At the robot"): is every object of a scene
// graspable from the detector's top-N grasps after NMS? The paper's rectangle metric (ragrasp/core/metric.h)
// decides whether a grasp matches a label; an object is found by the top N when one of those N grasps matches
// one of its labels.
#include <array>
#include <vector>

#include "ragrasp/core/grasp.h"
#include "ragrasp/core/metric.h"

namespace ragrasp {

inline constexpr int kMaxTopN = 5;  // the report covers N = 1 .. kMaxTopN

// Which object each label belongs to when the label file does not say: labels whose rectangles overlap (a
// positive intersection area) are one object, and so is every chain of them (connected components). Returns
// one id per label, 0 .. objects-1, numbered in order of each object's first label.
std::vector<int> group_labels_into_objects(const std::vector<Grasp>& labels);

struct MultiObjectResult {
  int scenes = 0, objects = 0;
  // Entry n-1 for the top n grasps: objects found, grasps returned, grasps that match some label, and
  // scenes in which every object was found.
  std::array<int, kMaxTopN> objects_found{}, grasps_returned{}, grasps_correct{}, scenes_complete{};

  // For the top n, n in 1 .. kMaxTopN (std::out_of_range otherwise).
  double object_recall(int n) const;    // objects_found / objects; 0 with no objects
  double grasp_precision(int n) const;  // grasps_correct / grasps_returned; 0 with no grasps returned
  double scene_complete(int n) const;   // scenes_complete / scenes; 0 with no scenes
};

class MultiObjectAccumulator {
 public:
  // One scene: its grasps after NMS, most confident first (any number; the top n of fewer than n grasps are
  // all of them), and its labels with one object id per label (ids are any non-negative integers; the scene
  // has as many objects as distinct ids). A grasp is correct when it matches one of the scene's labels (the
  // metric of ragrasp/core/metric.h at these thresholds), and finds the objects whose labels it matches.
  // Throws std::invalid_argument when there are no labels, the sizes differ or an id is negative.
  void add(const std::vector<Grasp>& ranked_grasps, const std::vector<Grasp>& labels,
           const std::vector<int>& object_ids, double max_angle_deg = kAngleThresholdDeg,
           double min_iou = kIouThreshold);
  const MultiObjectResult& result() const { return result_; }

 private:
  MultiObjectResult result_;
};

}  // namespace ragrasp
