#include "ragrasp/core/multi_object_metric.h"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>

#include "ragrasp/core/rotated_iou.h"

namespace ragrasp {
namespace {

double fraction(int count, int total) { return total > 0 ? static_cast<double>(count) / total : 0.0; }

int top_index(int n) {
  if (n < 1 || n > kMaxTopN)
    throw std::out_of_range(fmt::format("multi-object metric: top {} is outside 1..{}", n, kMaxTopN));
  return n - 1;
}

// The labels of each object, objects in increasing order of their ids.
std::vector<std::vector<Grasp>> labels_by_object(const std::vector<Grasp>& labels, const std::vector<int>& ids) {
  std::vector<int> distinct = ids;
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<std::vector<Grasp>> objects(distinct.size());
  for (size_t i = 0; i < labels.size(); ++i) {
    const auto at = std::lower_bound(distinct.begin(), distinct.end(), ids[i]) - distinct.begin();
    objects[at].push_back(labels[i]);
  }
  return objects;
}

}  // namespace

std::vector<int> group_labels_into_objects(const std::vector<Grasp>& labels) {
  std::vector<int> ids(labels.size(), -1);
  int objects = 0;
  for (size_t first = 0; first < labels.size(); ++first) {
    if (ids[first] >= 0) continue;
    // A new object: everything reachable from its first label through overlaps.
    std::vector<size_t> pending{first};
    ids[first] = objects;
    while (!pending.empty()) {
      const size_t i = pending.back();
      pending.pop_back();
      for (size_t j = first + 1; j < labels.size(); ++j) {
        if (ids[j] >= 0 || intersection_area(labels[i], labels[j]) <= 0) continue;
        ids[j] = objects;
        pending.push_back(j);
      }
    }
    ++objects;
  }
  return ids;
}

double MultiObjectResult::object_recall(int n) const { return fraction(objects_found[top_index(n)], objects); }
double MultiObjectResult::grasp_precision(int n) const {
  const int i = top_index(n);
  return fraction(grasps_correct[i], grasps_returned[i]);
}
double MultiObjectResult::scene_complete(int n) const { return fraction(scenes_complete[top_index(n)], scenes); }

void MultiObjectAccumulator::add(const std::vector<Grasp>& ranked_grasps, const std::vector<Grasp>& labels,
                                 const std::vector<int>& object_ids, double max_angle_deg, double min_iou) {
  if (labels.empty()) throw std::invalid_argument("multi-object metric: a scene without labels has nothing to find");
  if (labels.size() != object_ids.size())
    throw std::invalid_argument(
        fmt::format("multi-object metric: {} labels but {} object ids", labels.size(), object_ids.size()));
  for (size_t i = 0; i < object_ids.size(); ++i)
    if (object_ids[i] < 0)
      throw std::invalid_argument(
          fmt::format("multi-object metric: label {} has a negative object id ({})", i, object_ids[i]));
  const std::vector<std::vector<Grasp>> objects = labels_by_object(labels, object_ids);
  const int considered = std::min(static_cast<int>(ranked_grasps.size()), kMaxTopN);
  // matches[g][o]: grasp g is correct against the labels of object o. A grasp is correct against all the
  // scene's labels exactly when it is against those of some object.
  std::vector<std::vector<bool>> matches(considered, std::vector<bool>(objects.size()));
  for (int g = 0; g < considered; ++g)
    for (size_t o = 0; o < objects.size(); ++o)
      matches[g][o] = is_correct(ranked_grasps[g], objects[o], max_angle_deg, min_iou);

  ++result_.scenes;
  result_.objects += static_cast<int>(objects.size());
  std::vector<bool> found(objects.size(), false);
  int found_count = 0, correct = 0;
  for (int n = 1; n <= kMaxTopN; ++n) {
    const int i = n - 1;
    if (i < considered) {  // grasp i joins the top n
      correct += std::find(matches[i].begin(), matches[i].end(), true) != matches[i].end();
      for (size_t o = 0; o < objects.size(); ++o)
        if (matches[i][o] && !found[o]) found[o] = true, ++found_count;
    }
    result_.grasps_returned[i] += std::min(n, considered);
    result_.grasps_correct[i] += correct;
    result_.objects_found[i] += found_count;
    result_.scenes_complete[i] += found_count == static_cast<int>(objects.size());
  }
}

}  // namespace ragrasp
