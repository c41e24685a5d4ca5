#pragma once
// The paper's Table 2 for the model zoo: each model's size (parameters, MACs) and its speed as measured by
// `ragrasp bench`, beside the paper's own figures (ragrasp/report/paper_results.h).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ragrasp/core/image_size.h"

namespace ragrasp {

// The fastest inference path of a model at batch 1.
struct BenchBest {
  std::string path;  // as bench names it
  ImageSize input;   // the input size it ran at
  double images_per_s = 0;
  std::string device;  // where, when the file says
};

// Reads a `ragrasp bench --json` file: {"model", "input", "rows": [{"path", "batch", "images_per_s", ...}],
// ...}. Empty when it has no row at batch 1. Throws std::runtime_error naming the file when it cannot be
// read, is not such a file, or measured another model than `model`.
std::optional<BenchBest> read_bench_best(const std::string& path, const std::string& model);

struct ModelTableRow {
  std::string model;
  std::int64_t parameters = 0;  // as PyTorch counts them
  std::int64_t macs = 0;        // of one forward pass, as the paper's thop counts them (analysis/model_info.h)
  ImageSize input_size;
  std::optional<BenchBest> bench;  // empty: not measured ("-")
};

// A sentence on what the columns count, then | Model | Parameters (M) | GMACs | Images/s | Measured with |
// Paper parameters (M) | Paper GMACs | Paper images/s (A40) |, one row per model in the given order.
std::string model_table_markdown(const std::vector<ModelTableRow>& rows);

}  // namespace ragrasp
