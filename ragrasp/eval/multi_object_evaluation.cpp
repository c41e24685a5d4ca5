#include "ragrasp/eval/multi_object_evaluation.h"

#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <stdexcept>
#include <vector>

#include "datasets/nbmod_reader.h"
#include "ragrasp/core/files.h"
#include "ragrasp/deploy/predictor.h"
#include "ragrasp/eval/evaluator.h"
#include "ragrasp/io/checkpoint.h"

namespace ragrasp {

MultiObjectEvaluation evaluate_multi_object(const std::string& run_or_file, const std::string& root,
                                            const NmsOptions& nms, const InferenceOptions& inference, int batch_size) {
  if (batch_size < 1)
    throw std::invalid_argument(
        fmt::format("multi-object evaluation: the batch size must be at least 1, not {}", batch_size));
  MultiObjectEvaluation out;
  out.checkpoint = checkpoint_of_run(run_or_file);
  out.root = root;
  const CheckpointMeta meta = read_checkpoint_meta(out.checkpoint);
  out.model = meta.model;
  out.epoch = meta.epoch;

  NbmodReaderOptions reader;
  reader.subsets = {nbmod_subset_folder("MOS")};
  reader.depth_pattern.clear();
  const NbmodScan scan = scan_nbmod(root, reader);
  if (!scan.report.clean()) std::cerr << scan.report.format();
  out.skipped = static_cast<int>(scan.report.skipped);
  if (scan.samples.empty())
    throw std::runtime_error(fmt::format("{}: no multi-object scene under img/{}", root, reader.subsets.front()));

  Predictor predictor(checkpoint_config(out.checkpoint), out.checkpoint, inference);
  out.engine = predictor.engine().description();
  DetectOptions options;
  options.nms = nms;
  options.nms.max_grasps = std::max(nms.max_grasps, kMaxTopN);

  MultiObjectAccumulator metric;
  for (size_t first = 0; first < scan.samples.size(); first += batch_size) {
    const size_t last = std::min(scan.samples.size(), first + batch_size);
    std::vector<cv::Mat> images;
    for (size_t i = first; i < last; ++i) images.push_back(read_image(scan.samples[i].image_path));
    const std::vector<ImageDetections> detected = predictor.detect(images, options);
    for (size_t i = first; i < last; ++i) {
      const NbmodSample& sample = scan.samples[i];
      std::vector<Grasp> labels, ranked;
      for (const Grasp& g : sample.grasps) labels.push_back(canonical(g));
      for (const Detection& d : detected[i - first].detections) ranked.push_back(d.grasp);
      const bool has_ids = !sample.object_ids.empty();
      (has_ids ? out.scenes_with_ids : out.scenes_grouped) += 1;
      metric.add(ranked, labels, has_ids ? sample.object_ids : group_labels_into_objects(labels));
    }
  }
  out.result = metric.result();
  return out;
}

}  // namespace ragrasp
