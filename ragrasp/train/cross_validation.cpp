#include "ragrasp/train/cross_validation.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "ragrasp/core/files.h"
#include "ragrasp/core/metric.h"
#include "ragrasp/report/run_results.h"
#include "ragrasp/train/run_folder.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

constexpr const char* kPlanFile = "folds.json";

// mean and sample standard deviation of `values`.
std::pair<double, double> mean_and_std(const std::vector<double>& values) {
  double mean = 0;
  for (double v : values) mean += v / values.size();
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  return {mean, values.size() > 1 ? std::sqrt(squares / (values.size() - 1)) : 0.0};
}

std::string fold_dir(const std::string& dir, int k) { return (fs::path(dir) / fmt::format("fold-{}", k)).string(); }

void write_plan(const std::string& dir, const RunRecord& record, const FoldPlan& plan, const std::string& model) {
  const nlohmann::ordered_json json = {{"model", model},
                                       {"data", fs::absolute(record.data).lexically_normal().string()},
                                       {"folds", plan.folds},
                                       {"split", name_of(plan.split)},
                                       {"seed", plan.seed},
                                       {"validation_share", plan.validation_share},
                                       {"train_limit", record.train_limit},
                                       {"test_limit", record.test_limit},
                                       {"augment", record.augment}};
  write_file_atomically((fs::path(dir) / kPlanFile).string(), json.dump(1) + "\n");
}

// folds.md of a finished cross-validation.
std::string cross_validation_markdown(const std::string& model, const FoldPlan& plan,
                                      const CrossValidationResult& result) {
  std::string md = fmt::format("# {}-fold cross-validation: {}\n\n", plan.folds, model);
  md += fmt::format(
      "{}-wise folds (seed {}); each fold's best.ckpt was chosen on a {:g} % validation share of its training part, "
      "and its test fold was scored once, at the end. Accuracy: the most confident grasp of each test image, correct "
      "within {:g} deg and at IoU >= {:g} of some label.\n\n",
      name_of(plan.split), plan.seed, 100 * plan.validation_share, kAngleThresholdDeg, kIouThreshold);
  md += "| Fold | Test images | Best epoch | best.ckpt (%) | last.ckpt (%) | Run folder |\n|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < result.folds.size(); ++i) {
    const FoldScore& f = result.folds[i];
    md += fmt::format("| {} | {} | {} | {:.1f} | {:.1f} | `{}` |\n", i + 1, f.test_images, f.best_epoch, 100 * f.best,
                      100 * f.last, fs::path(f.run_dir).filename().string());
  }
  md += fmt::format("| **Mean ± std** | | | **{:.1f} ± {:.1f}** | {:.1f} ± {:.1f} | |\n", 100 * result.mean,
                    100 * result.std_dev, 100 * result.last_mean, 100 * result.last_std_dev);
  return md;
}

// Runs (or finishes) every fold of the folder, then writes the report.
CrossValidationResult run_folds(const std::string& dir, const Config& config, RunRecord record, const FoldPlan& plan,
                                TrainSettings settings) {
  CrossValidationResult out;
  out.dir = dir;
  std::vector<double> best, last;
  for (int k = 1; k <= plan.folds; ++k) {
    const std::string run = fold_dir(dir, k);
    if (!fs::is_regular_file(fs::path(run) / "results.json")) {
      if (fs::is_regular_file(fs::path(run) / "last.ckpt")) {
        resume_run(run, 0, settings);
      } else {
        fs::remove_all(run);  // started, but no epoch completed: start again
        record.folds = plan.folds, record.fold = k, record.fold_split = name_of(plan.split);
        record.split_seed = plan.seed, record.validation_share = plan.validation_share;
        settings.run_folder = run;
        train_new_run(config, record, settings);
      }
    }
    const RunResults r = read_results(run);
    FoldScore score{run, r.overall.images, r.epoch, r.mean.accuracy(), r.last ? r.last->mean.accuracy() : 0.0};
    out.folds.push_back(score);
    best.push_back(score.best), last.push_back(score.last);
  }
  std::tie(out.mean, out.std_dev) = mean_and_std(best);
  std::tie(out.last_mean, out.last_std_dev) = mean_and_std(last);
  nlohmann::ordered_json folds = nlohmann::ordered_json::array();
  for (const FoldScore& f : out.folds)
    folds.push_back({{"run", fs::path(f.run_dir).filename().string()},
                     {"test_images", f.test_images},
                     {"best_epoch", f.best_epoch},
                     {"best", f.best},
                     {"last", f.last}});
  const nlohmann::ordered_json json = {{"model", config.model.name}, {"folds", folds},
                                       {"mean", out.mean},           {"std_dev", out.std_dev},
                                       {"last_mean", out.last_mean}, {"last_std_dev", out.last_std_dev}};
  write_file_atomically((fs::path(dir) / "folds-result.json").string(), json.dump(1) + "\n");
  write_file_atomically((fs::path(dir) / "folds.md").string(), cross_validation_markdown(config.model.name, plan, out));
  return out;
}

}  // namespace

bool is_cross_validation(const std::string& dir) { return fs::is_regular_file(fs::path(dir) / kPlanFile); }

CrossValidationResult cross_validate(const Config& config, RunRecord record, const FoldPlan& plan,
                                     const TrainSettings& settings) {
  if (plan.folds < 2) throw std::invalid_argument(fmt::format("{} folds: at least 2", plan.folds));
  // <model>-folds-<n>: "RAGT-3/3 folds" sanitises to ragt-3-3-folds.
  const std::string dir = create_run_folder(settings.out_root, config.model.name + " folds");
  write_file_atomically((fs::path(dir) / "config.yaml").string(),
                        config_to_yaml(config, "The config every fold of this cross-validation trains."));
  write_plan(dir, record, plan, config.model.name);
  return run_folds(dir, config, std::move(record), plan, settings);
}

CrossValidationResult resume_cross_validation(const std::string& dir, const TrainSettings& settings) {
  const std::string path = (fs::path(dir) / kPlanFile).string();
  FoldPlan plan;
  RunRecord record;
  try {
    const auto json = nlohmann::json::parse(read_text_file(path));
    plan.folds = json.at("folds").get<int>();
    plan.split = parse_choice<FoldSplit>(json.at("split").get<std::string>(), "fold split");
    plan.seed = json.at("seed").get<std::uint64_t>();
    plan.validation_share = json.at("validation_share").get<double>();
    if (plan.folds < 2) throw std::runtime_error(fmt::format("'folds' is {}, not at least 2", plan.folds));
    if (!(plan.validation_share > 0 && plan.validation_share < 1))
      throw std::runtime_error(fmt::format("'validation_share' is {}, not between 0 and 1", plan.validation_share));
    record.data = json.at("data").get<std::string>();
    record.train_limit = json.at("train_limit").get<std::size_t>();
    record.test_limit = json.at("test_limit").get<std::size_t>();
    record.augment = json.at("augment").get<bool>();
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a cross-validation plan ({})", path, e.what()));
  }
  return run_folds(dir, load_config((fs::path(dir) / "config.yaml").string()), record, plan, settings);
}

}  // namespace ragrasp
