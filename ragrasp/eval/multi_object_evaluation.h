#pragma once
// A checkpoint on multi-object scenes (NBMOD's MOS subset; docs/deployment.md, "At the robot"): every scene of
// <root>/img/multi-object through the predictor with rotated NMS, its top 1..5 grasps scored per object
// (ragrasp/core/multi_object_metric.h) against the scene's labels in the image's own pixels.
#include <string>

#include "ragrasp/core/grasp_nms.h"
#include "ragrasp/core/multi_object_metric.h"
#include "ragrasp/deploy/inference_engine.h"

namespace ragrasp {

struct MultiObjectEvaluation {
  std::string checkpoint, model, root, engine;
  int epoch = 0;
  int scenes_with_ids = 0;  // scenes whose labels say which object each grasp belongs to
  int scenes_grouped = 0;   // scenes whose objects were found as connected groups of labels
  int skipped = 0;          // bad samples the reader skipped (reported on the way)
  MultiObjectResult result;
};

// `run_or_file` as evaluate_checkpoint takes it; `nms` gives the NMS thresholds (its max_grasps is raised to
// kMaxTopN where lower). Throws std::runtime_error naming the root when it holds no multi-object scene,
// std::invalid_argument for a batch size below 1.
MultiObjectEvaluation evaluate_multi_object(const std::string& run_or_file, const std::string& root,
                                            const NmsOptions& nms, const InferenceOptions& inference,
                                            int batch_size = 8);

}  // namespace ragrasp
