#pragma once
// The learning rate of each training step. The paper trains at a constant rate for 30 epochs from ImageNet
// weights; from scratch and over a few hundred steps, a linear warm-up (the transformers' attention
// otherwise collapses in the first steps at lr 1e-3) and a decay to `final_ratio` of the rate (cosine, or a
// straight line) learn far more. The rate depends on the step alone, so that a resumed run continues the
// same curve.
#include <array>
#include <cstdint>

#include "ragrasp/core/choices.h"

namespace ragrasp {

enum class LrDecay { kConstant, kCosine, kLinear };
constexpr std::array<Choice<LrDecay>, 3> choice_names(LrDecay) {
  return {{{LrDecay::kConstant, "constant"}, {LrDecay::kCosine, "cosine"}, {LrDecay::kLinear, "linear"}}};
}

struct LrSchedule {
  LrDecay decay = LrDecay::kConstant;
  std::int64_t warmup_steps = 0;  // linear from lr / warmup_steps up to lr
  double final_ratio = 0.0;       // cosine, linear: the last step's rate over the peak
};

// The rate of step `step` (0-based) of `total_steps`, for the peak rate `lr`.
double scheduled_lr(double lr, const LrSchedule& schedule, std::int64_t step, std::int64_t total_steps);

}  // namespace ragrasp
