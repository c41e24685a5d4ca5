// The learning-rate schedule of ragrasp/core/lr_schedule.h: known values of the warm-up and the cosine and linear
// decays.
#include <gtest/gtest.h>

#include <stdexcept>

#include "ragrasp/core/lr_schedule.h"

namespace ragrasp {
namespace {

TEST(LrSchedule, ConstantIsThePapersRateAtEveryStep) {
  const LrSchedule constant;
  for (std::int64_t step : {0, 1, 500, 9999}) EXPECT_DOUBLE_EQ(scheduled_lr(1e-3, constant, step, 10000), 1e-3);
}

TEST(LrSchedule, WarmupRisesLinearlyToThePeak) {
  LrSchedule s;
  s.warmup_steps = 4;
  EXPECT_DOUBLE_EQ(scheduled_lr(1e-3, s, 0, 100), 0.25e-3);
  EXPECT_DOUBLE_EQ(scheduled_lr(1e-3, s, 1, 100), 0.5e-3);
  EXPECT_DOUBLE_EQ(scheduled_lr(1e-3, s, 3, 100), 1e-3);
  EXPECT_DOUBLE_EQ(scheduled_lr(1e-3, s, 4, 100), 1e-3);
  EXPECT_DOUBLE_EQ(scheduled_lr(1e-3, s, 99, 100), 1e-3);
}

TEST(LrSchedule, CosineFallsFromThePeakToTheFinalRatio) {
  LrSchedule s;
  s.decay = LrDecay::kCosine;
  s.warmup_steps = 10;
  s.final_ratio = 0.1;
  // Steps 10..110 of 111: the peak at 10, halfway (60) the mean of peak and floor, the floor at the last step.
  EXPECT_DOUBLE_EQ(scheduled_lr(2e-3, s, 9, 111), 2e-3);
  EXPECT_DOUBLE_EQ(scheduled_lr(2e-3, s, 10, 111), 2e-3);
  EXPECT_NEAR(scheduled_lr(2e-3, s, 60, 111), 1.1e-3, 1e-15);
  EXPECT_NEAR(scheduled_lr(2e-3, s, 110, 111), 0.2e-3, 1e-15);
  // A resumed run that goes past the planned steps stays at the floor.
  EXPECT_NEAR(scheduled_lr(2e-3, s, 500, 111), 0.2e-3, 1e-15);
  for (std::int64_t step = 11; step < 111; ++step)
    EXPECT_LT(scheduled_lr(2e-3, s, step, 111), scheduled_lr(2e-3, s, step - 1, 111)) << step;
}

TEST(LrSchedule, LinearFallsInEqualStepsFromThePeakToTheFinalRatio) {
  LrSchedule s;
  s.decay = LrDecay::kLinear;
  s.warmup_steps = 10;
  s.final_ratio = 0;
  // Steps 10..110 of 111: the peak at 10, a quarter of the way (35) three quarters of it, zero at the last step.
  EXPECT_DOUBLE_EQ(scheduled_lr(2e-3, s, 10, 111), 2e-3);
  EXPECT_NEAR(scheduled_lr(2e-3, s, 35, 111), 1.5e-3, 1e-15);
  EXPECT_NEAR(scheduled_lr(2e-3, s, 110, 111), 0, 1e-15);
  EXPECT_NEAR(scheduled_lr(2e-3, s, 500, 111), 0, 1e-15);
  for (std::int64_t step = 11; step < 111; ++step)
    EXPECT_NEAR(scheduled_lr(2e-3, s, step - 1, 111) - scheduled_lr(2e-3, s, step, 111), 2e-5, 1e-15) << step;
  s.final_ratio = 0.1;
  EXPECT_NEAR(scheduled_lr(2e-3, s, 60, 111), 1.1e-3, 1e-15);  // halfway, as cosine: the mean of peak and floor
  EXPECT_NEAR(scheduled_lr(2e-3, s, 110, 111), 0.2e-3, 1e-15);
}

TEST(LrSchedule, DecayNamesRoundTripAndUnknownOnesAreRefused) {
  for (LrDecay d : {LrDecay::kConstant, LrDecay::kCosine, LrDecay::kLinear})
    EXPECT_EQ(parse_choice<LrDecay>(name_of(d), "decay"), d);
  EXPECT_THROW(parse_choice<LrDecay>("step", "decay"), std::invalid_argument);
}

}  // namespace
}  // namespace ragrasp
