#pragma once
// The rectangle metric of docs/method.md §5. A prediction (the single most confident box of an image, in
// model-input space) is correct when some label is within the angle threshold (degrees, modulo 180) and
// overlaps it with rotated IoU at or above the IoU threshold.
#include <array>
#include <map>
#include <string>
#include <vector>

#include "ragrasp/core/grasp.h"

namespace ragrasp {

inline constexpr double kAngleThresholdDeg = 30.0;  // the headline criterion
inline constexpr double kIouThreshold = 0.25;
// The sensitivity sweeps: angles at kIouThreshold, IoUs at kAngleThresholdDeg. Both start at the headline.
inline constexpr std::array<double, 5> kAngleSweepDeg{30, 25, 20, 15, 10};
inline constexpr std::array<double, 5> kIouSweep{0.25, 0.30, 0.35, 0.40, 0.45};

bool is_correct(const Grasp& prediction, const std::vector<Grasp>& labels, double max_angle_deg = kAngleThresholdDeg,
                double min_iou = kIouThreshold);

// Both sweeps for a set of images; entry i of each array belongs to threshold i of its sweep.
struct SweepResult {
  int images = 0;
  std::array<int, 5> angle_correct{};
  std::array<int, 5> iou_correct{};
  std::array<double, 5> angle_accuracy{};  // fractions in [0, 1]; 0 when there are no images
  std::array<double, 5> iou_accuracy{};

  double accuracy() const { return angle_accuracy[0]; }  // at the headline thresholds
};

// The paper's mean row: accuracies averaged over the subsets (not pooled over images); counts and images
// are summed. Throws std::invalid_argument when given no subsets.
SweepResult mean_of_subsets(const std::vector<SweepResult>& subsets);

// Several sets of images as one: counts and images summed, accuracies of the sums (for runs of one model on the
// same test images, each accuracy is the mean of the runs'). No sets: an empty result.
SweepResult pooled(const std::vector<SweepResult>& sets);

// Collects images one at a time, overall and per named subset (e.g. "SSS", "NSS").
class MetricAccumulator {
 public:
  // One image: its most confident prediction and all of its labels. An empty subset counts the image
  // only overall.
  void add(const Grasp& prediction, const std::vector<Grasp>& labels, const std::string& subset = {});
  // One image without a prediction: wrong at every threshold.
  void add_miss(const std::string& subset = {});

  SweepResult overall() const;
  // Throws std::out_of_range naming the subset when no image was added under it.
  SweepResult subset(const std::string& name) const;
  std::vector<std::string> subsets() const;  // sorted by name
  // mean_of_subsets over every subset; throws std::invalid_argument when there are none.
  SweepResult subset_mean() const;
  // The paper's headline figure: the subsets' mean when the images fall into several subsets, else all images.
  SweepResult mean_row() const;

  // The counts (images, then the angle and IoU counts of each threshold) overall and of each of `subsets`, in
  // that order, as one list of numbers; add_counts adds such a list back. Ranks that scored shards of one split
  // add up their lists to pool them. A subset without images stays absent.
  static constexpr std::size_t kCountsPerEntry = 1 + kAngleSweepDeg.size() + kIouSweep.size();
  std::vector<double> counts(const std::vector<std::string>& subsets) const;
  // Throws std::invalid_argument when the list's length does not match `subsets`.
  void add_counts(const std::vector<std::string>& subsets, const std::vector<double>& counts);

 private:
  SweepResult overall_;  // counts only; accuracies are filled in on the way out
  std::map<std::string, SweepResult> subsets_;
};

}  // namespace ragrasp
