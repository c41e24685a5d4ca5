#include "ragrasp/core/label_weighting.h"

#include <fmt/format.h>

#include <stdexcept>

namespace ragrasp {

std::vector<float> label_weights(const std::vector<double>& centre_offsets, std::size_t grasps,
                                 const LabelWeighting& weighting, const std::string& where) {
  if (centre_offsets.empty() && grasps > 0)
    throw std::invalid_argument(fmt::format(
        "{}: weighted grasp labels need each grasp's centre offset, and these labels have none (ragrasp synth "
        "writes them)",
        where));
  if (centre_offsets.size() != grasps)
    throw std::invalid_argument(
        fmt::format("{}: {} centre offsets for {} grasps", where, centre_offsets.size(), grasps));
  std::vector<float> weights;
  weights.reserve(grasps);
  for (double offset : centre_offsets)
    weights.push_back(static_cast<float>(offset <= weighting.centre_zone ? 1.0 : weighting.outer_weight));
  return weights;
}

}  // namespace ragrasp
