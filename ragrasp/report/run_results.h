#pragma once
// What a training run reports about its result: results.md (the paper's accuracy table and both sensitivity
// sweeps) and results.json, both in the run folder. The sweep report and the fold report read results.json
// back.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ragrasp/core/metric.h"

namespace ragrasp {

// A checkpoint's accuracy on the test images: per subset (SSS, NSS; empty for data sets without them), their
// mean (the paper's), and over all images.
struct TestScore {
  SweepResult sss, nss, mean, overall;
};

struct RunResults {
  std::string model, run_dir, checkpoint;  // the checkpoint the run's result is (best.ckpt)
  int epoch = 0;                           // its epoch
  int epochs = 0;                          // epochs trained in all
  SweepResult sss, nss, mean, overall;     // best.ckpt on the test images
  std::optional<TestScore> last;           // last.ckpt on the same images, when scored
  // Set when the scores above average each image over its flips (model.flip_average): best.ckpt in one pass
  // an image, the paper's way, on the same images.
  std::optional<TestScore> single_pass;
  std::string selection;            // what chose best.ckpt (validation images, or the test images)
  std::string weights_start;        // how the weights started (from scratch, an ImageNet backbone)
  nlohmann::ordered_json training;  // anything else worth recording (anchors, speed, data)
  std::vector<std::string> notes;   // sentences results.md shows under its heading (e.g. a precision fallback)
};

// <run_dir>/results.md and <run_dir>/results.json, each atomically.
void write_results(const std::string& run_dir, const RunResults& results);

// <run_dir>/results.json. Throws std::runtime_error naming the file when it is missing or not such a file.
RunResults read_results(const std::string& run_dir);

}  // namespace ragrasp
