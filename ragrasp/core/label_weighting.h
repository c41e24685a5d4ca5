#pragma once
// Weighted grasp labels, the paper's proposed fix for long fruit: a grasp near the middle of its object
// is a sure grasp, one towards a tip less so. A positive anchor's confidence target and the weight of its
// regression loss are 1 for grasps whose centre offset (datasets/label_io.h) is at most `centre_zone`,
// and `outer_weight` beyond it. Round fruit have offset 0, so only long fruit are affected.
#include <string>
#include <vector>

namespace ragrasp {

struct LabelWeighting {
  bool enabled = false;
  double centre_zone = 0.5;   // centre offsets up to this count as the middle
  double outer_weight = 0.6;  // weight of the grasps farther out, in (0, 1]
};

// One weight per grasp. Throws std::invalid_argument naming `where` (the label file) when the offsets
// are missing (the labels were not made by `ragrasp synth`) or do not match the grasps in number.
std::vector<float> label_weights(const std::vector<double>& centre_offsets, std::size_t grasps,
                                 const LabelWeighting& weighting, const std::string& where);

}  // namespace ragrasp
