#pragma once
// Builds any of the RA-GraspNet models from its configuration.
#include "models/grasp_net.h"
#include "ragrasp/config.h"

namespace ragrasp {

// Fresh weights, initialised as `model.init` says.
models::GraspNet build_model(const ModelConfig& model);

}  // namespace ragrasp
