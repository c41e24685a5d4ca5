#include "ragrasp/core/lr_schedule.h"

#include <algorithm>
#include <cmath>

namespace ragrasp {

double scheduled_lr(double lr, const LrSchedule& schedule, std::int64_t step, std::int64_t total_steps) {
  if (step < schedule.warmup_steps)
    return lr * static_cast<double>(step + 1) / static_cast<double>(schedule.warmup_steps);
  if (schedule.decay == LrDecay::kConstant) return lr;
  const std::int64_t span = std::max<std::int64_t>(1, total_steps - schedule.warmup_steps - 1);
  const double progress = std::clamp(static_cast<double>(step - schedule.warmup_steps) / span, 0.0, 1.0);
  const double r = schedule.final_ratio;
  const double remaining = schedule.decay == LrDecay::kLinear ? 1 - progress : 0.5 * (1 + std::cos(M_PI * progress));
  return lr * (r + (1 - r) * remaining);
}

}  // namespace ragrasp
