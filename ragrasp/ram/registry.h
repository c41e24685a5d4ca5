#pragma once
// Builds any of the RA-GraspNet models from its configuration, and copies of built ones.
#include "models/grasp_net.h"
#include "ragrasp/core/config.h"

namespace ragrasp {

// Fresh weights, initialised as `model.init` says. Throws std::invalid_argument naming a width of model.head that
// the architecture needs and `model.head` lacks (a config read from a file has them all).
models::GraspNet build_model(const ModelConfig& model);

// Copies every parameter and buffer of `from` into `to` by name; the two must have the same names and shapes
// (throws std::runtime_error naming a tensor that one of them lacks, else the first whose shapes differ).
void copy_weights(models::GraspNet& from, models::GraspNet& to);

// A new build of `model` holding `net`'s weights, on net's device, in eval mode; `net` is not changed.
models::GraspNet clone_model(const ModelConfig& model, models::GraspNet& net);

}  // namespace ragrasp
