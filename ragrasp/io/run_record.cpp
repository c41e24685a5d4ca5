#include "ragrasp/io/run_record.h"

#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "datasets/folds.h"
#include "ragrasp/core/files.h"

namespace ragrasp {

namespace fs = std::filesystem;

void write_run_record(const std::string& run_dir, const RunRecord& r) {
  nlohmann::ordered_json json = {{"data", fs::absolute(r.data).lexically_normal().string()},
                                 {"train_limit", r.train_limit},
                                 {"test_limit", r.test_limit},
                                 {"augment", r.augment}};
  if (!r.precision_fallback.empty()) json["precision_fallback"] = r.precision_fallback;
  if (!r.weights_start.empty()) json["weights_start"] = r.weights_start;
  json["validation_share"] = r.validation_share;
  json["split_seed"] = r.split_seed;
  if (r.folds > 0) json.update({{"folds", r.folds}, {"fold", r.fold}, {"fold_split", r.fold_split}});
  write_file_atomically((fs::path(run_dir) / "run.json").string(), json.dump(1) + "\n");
}

RunRecord read_run_record(const std::string& run_dir) {
  const std::string path = (fs::path(run_dir) / "run.json").string();
  if (!fs::is_regular_file(path)) throw std::runtime_error(fmt::format("{}: cannot open (not a run folder?)", path));
  try {
    const auto json = nlohmann::json::parse(read_text_file(path));
    RunRecord r;
    r.data = json.at("data").get<std::string>();
    r.train_limit = json.at("train_limit").get<std::size_t>();
    r.test_limit = json.at("test_limit").get<std::size_t>();
    r.augment = json.at("augment").get<bool>();
    r.precision_fallback = json.value("precision_fallback", "");
    r.weights_start = json.value("weights_start", "");
    r.folds = json.value("folds", 0);
    r.fold = json.value("fold", 0);
    r.fold_split = json.value("fold_split", r.fold_split);
    // Checked here, so that a bad value names run.json rather than surfacing in the split.
    if (r.folds < 0 || r.folds == 1)
      throw std::runtime_error(fmt::format("{}: 'folds' is {}: 0 (no cross-validation) or at least 2", path, r.folds));
    if (r.folds == 0 && r.fold != 0)
      throw std::runtime_error(fmt::format("{}: 'fold' is {} without 'folds'", path, r.fold));
    if (r.folds > 0 && (r.fold < 1 || r.fold > r.folds))
      throw std::runtime_error(fmt::format("{}: 'fold' is {}, not a fold from 1 to {}", path, r.fold, r.folds));
    if (!is_choice<FoldSplit>(r.fold_split))
      throw std::runtime_error(
          fmt::format("{}: 'fold_split' is '{}', not {}", path, r.fold_split, choice_list<FoldSplit>()));
    r.validation_share = json.value("validation_share", 0.0);
    if (r.validation_share != kPreparedValidation && !is_share(r.validation_share))
      throw std::runtime_error(
          fmt::format("{}: 'validation_share' is {}, not a share from 0 to 1 (or {}: the prepared "
                      "validation split)",
                      path, r.validation_share, kPreparedValidation));
    r.split_seed = json.value("split_seed", kDefaultSplitSeed);
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a complete run record: {}", path, e.what()));
  }
}

}  // namespace ragrasp
