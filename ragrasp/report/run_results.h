#pragma once
// What a training run reports about its result: results.md (the paper's accuracy table and both sensitivity
// sweeps) and results.json, both in the run folder. The sweep report reads results.json back.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ragrasp/core/metric.h"

namespace ragrasp {

struct RunResults {
  std::string model, run_dir, checkpoint;  // the checkpoint evaluated (best.ckpt)
  int epoch = 0;                           // its epoch
  int epochs = 0;                          // epochs trained in all
  SweepResult sss, nss, mean, overall;
  nlohmann::ordered_json training;  // anything else worth recording (anchors, speed, data)
  std::vector<std::string> notes;   // sentences results.md shows under its heading (e.g. a precision fallback)
};

// <run_dir>/results.md and <run_dir>/results.json, each atomically.
void write_results(const std::string& run_dir, const RunResults& results);

// <run_dir>/results.json. Throws std::runtime_error naming the file when it is missing or not such a file.
RunResults read_results(const std::string& run_dir);

}  // namespace ragrasp
