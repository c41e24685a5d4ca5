#pragma once
// An exponential moving average of a network's weights (and its BatchNorm statistics), the copy that a
// short run evaluates and saves: from scratch on a few thousand steps, the raw weights still move a
// lot from one step to the next and a test score after an epoch depends on where the last steps left
// them. The average follows the raw weights and never feeds back into training.
#include <cstdint>

#include "models/grasp_net.h"
#include "ragrasp/train/parameter_update.h"

namespace ragrasp {

// The averaging rate of update number `step` (0-based) for the configured `decay`: min(decay,
// (1 + step) / (10 + step)), so that the first updates, taken from random weights, are soon forgotten.
double average_decay(double decay, std::int64_t step);

// The parameters' side of update number `step`: averaged = d * averaged + (1 - d) * current with d =
// average_decay(decay, step), taken in the optimiser's pass right after each parameter's update
// (update_parameters). Both networks must have the same layout (built from the same config).
AverageStep average_step(models::GraspNet& averaged, models::GraspNet& current, double decay, std::int64_t step);

// The buffers' side: the same mix for every floating-point buffer (BatchNorm's running statistics); integer
// buffers (BatchNorm's batch counter) are copied.
void update_averaged_buffers(models::GraspNet& averaged, models::GraspNet& current, double decay, std::int64_t step);

}  // namespace ragrasp
