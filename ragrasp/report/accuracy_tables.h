#pragma once
// Evaluation output: the JSON of one set of images, and Markdown tables in the paper's layout.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ragrasp/core/metric.h"

namespace ragrasp {

// {"images": n, "angle_sweep": {"30": acc, ..., "10": acc}, "iou_sweep": {"0.25": acc, ..., "0.45": acc}},
// accuracies as fractions, keys in sweep order (hence ordered_json).
nlohmann::ordered_json sweep_json(const SweepResult& result);
// The inverse of sweep_json; the counts are the accuracies times the images, rounded. Throws
// std::runtime_error saying what is missing or of the wrong type.
SweepResult sweep_from_json(const nlohmann::json& json);

// A fraction as a percentage with one decimal, as the tables print it: 0.9876 -> "98.8".
std::string percent(double fraction);

// One row of Table 3: a model's results on the two test subsets.
struct ModelResults {
  std::string model;
  SweepResult sss, nss;
};

// Table 3: | Model | SSS (%) | NSS (%) | Mean (%) | at the headline thresholds, one decimal; the mean is
// that of the two subset accuracies.
std::string accuracy_table_markdown(const std::vector<ModelResults>& models);
// Table 3's header and rule, which accuracy_table_markdown and the sweep report's tables begin with.
inline constexpr const char* kAccuracyTableHead = "| Model | SSS (%) | NSS (%) | Mean (%) |\n|---|---|---|---|\n";

// The sensitivity tables: rows SSS, NSS and their mean, one column per threshold, in % with one decimal.
std::string angle_sweep_markdown(const SweepResult& sss, const SweepResult& nss);
std::string iou_sweep_markdown(const SweepResult& sss, const SweepResult& nss);
// The same for several models, as the paper lays them out: | Model | Subset | thresholds... |, a row group
// of SSS, NSS and Mean per model, the model named on the group's first row.
std::string angle_sweep_markdown(const std::vector<ModelResults>& models);
std::string iou_sweep_markdown(const std::vector<ModelResults>& models);

}  // namespace ragrasp
