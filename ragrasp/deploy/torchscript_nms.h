#pragma once
// Rotated NMS inside a TorchScript archive (docs/deployment.md, "At the robot"): the same greedy selection as
// ragrasp/core/grasp_nms.h, written in TorchScript's own operators (no custom op), so that an exported archive
// returns a robot's grasps with nothing of ragrasp beside it.
#include <torch/csrc/jit/api/module.h>
#include <torch/torch.h>

#include "ragrasp/core/grasp_nms.h"

namespace ragrasp {

// Wraps `decoding_net` (forward(images) -> [N, M, 6] rows confidence, cx, cy, w, h, theta_deg) into a module
// whose forward(images) returns [N, K, 6] with K = options.max_grasps (>= 1): each image's grasps after
// confidence filtering and NMS, most confident first, theta in [0, 180), padded with rows of zeros. Its method
// select(boxes [N, M, 6]) -> [N, K, 6] is the selection alone. The thresholds are attributes of the module
// (min_confidence, nms_iou, nms_angle, max_grasps). Throws std::invalid_argument when max_grasps < 1.
torch::jit::Module with_grasp_selection(const torch::jit::Module& decoding_net, const NmsOptions& options);

// The library's selection (select_detections, then rotated_nms) in the archive's layout [N, K, 6], on the CPU
// in float32: what an archive's select must return for the same boxes.
torch::Tensor select_grasps(const torch::Tensor& decoded, const NmsOptions& options);

}  // namespace ragrasp
