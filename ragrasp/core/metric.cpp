#include "ragrasp/core/metric.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "ragrasp/core/rotated_iou.h"

namespace ragrasp {
namespace {

// What both sweeps need from one image: the smallest angle distance among labels that pass the headline
// IoU, and the largest IoU among labels that pass the headline angle.
struct ImageScore {
  double best_angle = std::numeric_limits<double>::infinity();
  double best_iou = -1;
};

ImageScore score_image(const Grasp& prediction, const std::vector<Grasp>& labels) {
  ImageScore score;
  const double predicted_deg = degrees(prediction.theta);
  for (const Grasp& label : labels) {
    const double angle = angle_distance_deg(predicted_deg, degrees(label.theta));
    const double iou = rotated_iou(prediction, label);
    if (iou >= kIouThreshold) score.best_angle = std::min(score.best_angle, angle);
    if (angle <= kAngleThresholdDeg) score.best_iou = std::max(score.best_iou, iou);
  }
  return score;
}

void add_score(SweepResult& counts, const ImageScore& score) {
  ++counts.images;
  for (size_t i = 0; i < kAngleSweepDeg.size(); ++i) counts.angle_correct[i] += score.best_angle <= kAngleSweepDeg[i];
  for (size_t i = 0; i < kIouSweep.size(); ++i) counts.iou_correct[i] += score.best_iou >= kIouSweep[i];
}

SweepResult with_accuracies(SweepResult r) {
  for (size_t i = 0; i < r.angle_correct.size(); ++i)
    r.angle_accuracy[i] = r.images > 0 ? static_cast<double>(r.angle_correct[i]) / r.images : 0.0;
  for (size_t i = 0; i < r.iou_correct.size(); ++i)
    r.iou_accuracy[i] = r.images > 0 ? static_cast<double>(r.iou_correct[i]) / r.images : 0.0;
  return r;
}

}  // namespace

bool is_correct(const Grasp& prediction, const std::vector<Grasp>& labels, double max_angle_deg, double min_iou) {
  const double predicted_deg = degrees(prediction.theta);
  return std::any_of(labels.begin(), labels.end(), [&](const Grasp& label) {
    return angle_distance_deg(predicted_deg, degrees(label.theta)) <= max_angle_deg &&
           rotated_iou(prediction, label) >= min_iou;
  });
}

SweepResult mean_of_subsets(const std::vector<SweepResult>& subsets) {
  if (subsets.empty()) throw std::invalid_argument("mean_of_subsets: no subsets");
  SweepResult mean;
  for (const SweepResult& s : subsets) {
    mean.images += s.images;
    for (size_t i = 0; i < mean.angle_correct.size(); ++i) {
      mean.angle_correct[i] += s.angle_correct[i];
      mean.angle_accuracy[i] += s.angle_accuracy[i] / subsets.size();
    }
    for (size_t i = 0; i < mean.iou_correct.size(); ++i) {
      mean.iou_correct[i] += s.iou_correct[i];
      mean.iou_accuracy[i] += s.iou_accuracy[i] / subsets.size();
    }
  }
  return mean;
}

SweepResult pooled(const std::vector<SweepResult>& sets) {
  SweepResult sum;
  for (const SweepResult& s : sets) {
    sum.images += s.images;
    for (size_t i = 0; i < sum.angle_correct.size(); ++i) sum.angle_correct[i] += s.angle_correct[i];
    for (size_t i = 0; i < sum.iou_correct.size(); ++i) sum.iou_correct[i] += s.iou_correct[i];
  }
  return with_accuracies(sum);
}

void MetricAccumulator::add(const Grasp& prediction, const std::vector<Grasp>& labels, const std::string& subset) {
  const ImageScore score = score_image(prediction, labels);
  add_score(overall_, score);
  if (!subset.empty()) add_score(subsets_[subset], score);
}

void MetricAccumulator::add_miss(const std::string& subset) {
  const ImageScore wrong;  // no label within any threshold
  add_score(overall_, wrong);
  if (!subset.empty()) add_score(subsets_[subset], wrong);
}

SweepResult MetricAccumulator::overall() const { return with_accuracies(overall_); }

SweepResult MetricAccumulator::subset(const std::string& name) const {
  const auto it = subsets_.find(name);
  if (it == subsets_.end()) throw std::out_of_range("metric: no images in subset '" + name + "'");
  return with_accuracies(it->second);
}

std::vector<std::string> MetricAccumulator::subsets() const {
  std::vector<std::string> names;
  for (const auto& [name, counts] : subsets_) names.push_back(name);
  return names;
}

SweepResult MetricAccumulator::subset_mean() const {
  std::vector<SweepResult> results;
  for (const auto& [name, counts] : subsets_) results.push_back(with_accuracies(counts));
  return mean_of_subsets(results);
}

SweepResult MetricAccumulator::mean_row() const { return subsets_.size() > 1 ? subset_mean() : overall(); }

namespace {

void append_counts(const SweepResult& r, std::vector<double>& out) {
  out.push_back(r.images);
  for (int c : r.angle_correct) out.push_back(c);
  for (int c : r.iou_correct) out.push_back(c);
}

void add_counts_to(SweepResult& r, const double* in) {
  r.images += static_cast<int>(std::lround(in[0]));
  for (std::size_t t = 0; t < r.angle_correct.size(); ++t) {
    r.angle_correct[t] += static_cast<int>(std::lround(in[1 + t]));
    r.iou_correct[t] += static_cast<int>(std::lround(in[1 + r.angle_correct.size() + t]));
  }
}

}  // namespace

std::vector<double> MetricAccumulator::counts(const std::vector<std::string>& subsets) const {
  std::vector<double> out;
  append_counts(overall_, out);
  for (const std::string& name : subsets) {
    const auto it = subsets_.find(name);
    append_counts(it == subsets_.end() ? SweepResult{} : it->second, out);
  }
  return out;
}

void MetricAccumulator::add_counts(const std::vector<std::string>& subsets, const std::vector<double>& counts) {
  if (counts.size() != kCountsPerEntry * (subsets.size() + 1))
    throw std::invalid_argument("metric: " + std::to_string(counts.size()) + " counts for " +
                                std::to_string(subsets.size()) + " subsets");
  add_counts_to(overall_, counts.data());
  for (std::size_t i = 0; i < subsets.size(); ++i) {
    const double* entry = counts.data() + kCountsPerEntry * (i + 1);
    if (entry[0] > 0) add_counts_to(subsets_[subsets[i]], entry);
  }
}

}  // namespace ragrasp
