#include "ragrasp/train/weight_average.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace ragrasp {

namespace {

// Every parameter and buffer of both networks, in the same (registration) order.
template <typename F>
void for_each_pair(models::GraspNet& to, models::GraspNet& from, F f) {
  const auto tp = to->parameters(), fp = from->parameters();
  const auto tb = to->buffers(), fb = from->buffers();
  if (tp.size() != fp.size() || tb.size() != fb.size())
    throw std::invalid_argument(fmt::format("weight average: {} parameters and {} buffers against {} and {}", tp.size(),
                                            tb.size(), fp.size(), fb.size()));
  torch::NoGradGuard no_grad;
  for (std::size_t i = 0; i < tp.size(); ++i) f(tp[i], fp[i]);
  for (std::size_t i = 0; i < tb.size(); ++i) f(tb[i], fb[i]);
}

}  // namespace

double average_decay(double decay, std::int64_t step) {
  return std::min(decay, (1.0 + static_cast<double>(step)) / (10.0 + static_cast<double>(step)));
}

void update_weight_average(models::GraspNet& averaged, models::GraspNet& current, double decay, std::int64_t step) {
  const double d = average_decay(decay, step);
  for_each_pair(averaged, current, [d](torch::Tensor a, const torch::Tensor& c) {
    if (a.is_floating_point())
      a.lerp_(c, 1.0 - d);
    else
      a.copy_(c);
  });
}

}  // namespace ragrasp
