#pragma once
// Builds any of the RA-GraspNet models from its configuration, and copies of built ones.
#include "models/grasp_net.h"
#include "ragrasp/core/config.h"

namespace ragrasp {

// Fresh weights, initialised as `model.init` says.
models::GraspNet build_model(const ModelConfig& model);

// Copies every parameter and buffer of `from` into `to` by name; the two must have the same names and shapes
// (throws std::runtime_error naming the first that differs).
void copy_weights(models::GraspNet& from, models::GraspNet& to);

// A new build of `model` holding `net`'s weights, on net's device, in eval mode; `net` is not changed.
models::GraspNet clone_model(const ModelConfig& model, models::GraspNet& net);

}  // namespace ragrasp
