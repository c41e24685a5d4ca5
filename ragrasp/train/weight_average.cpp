#include "ragrasp/train/weight_average.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace ragrasp {

namespace {

void check_same_layout(models::GraspNet& averaged, models::GraspNet& current) {
  const std::size_t ap = averaged->parameters().size(), cp = current->parameters().size();
  const std::size_t ab = averaged->buffers().size(), cb = current->buffers().size();
  if (ap != cp || ab != cb)
    throw std::invalid_argument(
        fmt::format("weight average: {} parameters and {} buffers against {} and {}", ap, ab, cp, cb));
}

}  // namespace

double average_decay(double decay, std::int64_t step) {
  return std::min(decay, (1.0 + static_cast<double>(step)) / (10.0 + static_cast<double>(step)));
}

AverageStep average_step(models::GraspNet& averaged, models::GraspNet& current, double decay, std::int64_t step) {
  check_same_layout(averaged, current);
  return {averaged->parameters(), static_cast<float>(1.0 - average_decay(decay, step))};
}

void update_averaged_buffers(models::GraspNet& averaged, models::GraspNet& current, double decay, std::int64_t step) {
  check_same_layout(averaged, current);
  const double d = average_decay(decay, step);
  const auto to = averaged->buffers(), from = current->buffers();
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < to.size(); ++i) {
    torch::Tensor a = to[i];
    if (a.is_floating_point())
      a.lerp_(from[i], 1.0 - d);
    else
      a.copy_(from[i]);
  }
}

}  // namespace ragrasp
