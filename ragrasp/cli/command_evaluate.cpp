// ragrasp evaluate: the rectangle metric of docs/method.md §5 and its two sensitivity sweeps. The boxes come
// from a stored predictions CSV, or from a checkpoint run on a prepared set; the report (JSON, Markdown,
// screen) is the same whatever their source.
#include <array>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/metric.h"
#include "ragrasp/eval/evaluator.h"
#include "ragrasp/eval/predictions_io.h"
#include "ragrasp/report/accuracy_tables.h"

namespace ragrasp::cli {

namespace fs = std::filesystem;

namespace {

struct EvaluateArgs {
  // Stored-predictions mode.
  std::string predictions, labels;
  int input_size = kPaperInputSize;
  std::string duplicates = name_of(DuplicateRows::kRefuse);
  // Checkpoint mode: a run folder or a ragrasp checkpoint, on a prepared set.
  std::string checkpoint, data;
  std::string images = "test";
  InferenceFlags flags;  // how the checkpoint runs
  // The report.
  std::string json, markdown;
};

PredictionScore run_predictions_mode(const EvaluateArgs& args) {
  if (!fs::is_regular_file(args.predictions))
    throw std::runtime_error(fmt::format("{}: no such predictions file", args.predictions));
  if (!fs::is_directory(args.labels)) throw std::runtime_error(fmt::format("{}: no such labels folder", args.labels));
  return score_predictions(args.predictions, args.labels, args.input_size,
                           parse_choice<DuplicateRows>(args.duplicates, "--duplicates"));
}

// One row per subset (images named <subset>/<stem>), their mean when there are several, then all images.
std::string sweep_table(const MetricAccumulator& metric, const std::vector<std::string>& headers,
                        std::array<double, 5> SweepResult::*accuracies) {
  std::string table = "| Set | Images |", rule = "|---|---|";
  for (const std::string& h : headers) table += " " + h + " |", rule += "---|";
  table += "\n" + rule + "\n";
  const auto row = [&](const std::string& name, const SweepResult& r) {
    table += fmt::format("| {} | {} |", name, r.images);
    for (double a : r.*accuracies) table += fmt::format(" {:.1f} |", 100.0 * a);
    table += "\n";
  };
  const std::vector<std::string> subsets = metric.subsets();
  for (const std::string& s : subsets) row(s, metric.subset(s));
  if (subsets.size() > 1) row("Mean", metric.subset_mean());
  row("All", metric.overall());
  return table;
}

std::string sweeps_markdown(const MetricAccumulator& metric) {
  std::vector<std::string> angles, ious;
  for (double a : kAngleSweepDeg) angles.push_back(fmt::format("{:g}°", a));
  for (double t : kIouSweep) ious.push_back(fmt::format("{:.2f}", t));
  return fmt::format(
      "## Angle sweep (IoU >= {:.2f}), accuracy %\n\n{}\n## IoU sweep (angle <= {:g}°), accuracy %\n\n{}",
      kIouThreshold, sweep_table(metric, angles, &SweepResult::angle_accuracy), kAngleThresholdDeg,
      sweep_table(metric, ious, &SweepResult::iou_accuracy));
}

// The tables on screen and in --markdown; in --json the overall sweeps and `extra`.
void report(const MetricAccumulator& metric, const EvaluateArgs& args, const std::string& source,
            const std::string& notes = "", const nlohmann::ordered_json& extra = nlohmann::ordered_json::object()) {
  const std::string tables = sweeps_markdown(metric);
  std::cout << fmt::format("evaluate: {} images, {}\n{}\n{}", metric.overall().images, source, notes, tables);
  nlohmann::ordered_json json = sweep_json(metric.overall());
  json.update(extra);
  write_file_atomically(args.json, json.dump(1) + "\n");
  if (!args.markdown.empty())
    write_file_atomically(args.markdown, fmt::format("# Evaluation: {}\n\n{}{}", source, notes, tables));
}

void report_predictions(const PredictionScore& score, const EvaluateArgs& args) {
  std::string notes;
  if (!score.missing.empty())
    notes += fmt::format("{} labelled images have no prediction and count as wrong (the first: {})\n",
                         score.missing.size(), score.missing.front());
  if (score.dropped > 0)
    notes += fmt::format("{} rows dropped as less confident boxes of an image already scored\n", score.dropped);
  const nlohmann::ordered_json extra = {{"rows", score.rows},
                                        {"dropped_rows", score.dropped},
                                        {"missing", score.missing.size()},
                                        {"missing_images", score.missing}};
  report(score.metric, args, fmt::format("predictions {} against labels {}", args.predictions, args.labels), notes,
         extra);
}

}  // namespace

void add_evaluate_command(CLI::App& app) {
  auto args = std::make_shared<EvaluateArgs>();
  auto* cmd =
      app.add_subcommand("evaluate", "Grasp accuracy (angle and IoU sweeps) of stored predictions or a checkpoint");
  cmd->add_option("--predictions", args->predictions,
                  "CSV: image,cx,cy,w,h,theta_deg[,confidence] in model-input pixels");
  cmd->add_option("--labels", args->labels,
                  "Folder of label files <image>.xml (raw pixels) or <image>.txt; every one is scored");
  cmd->add_option("--input-size", args->input_size, "Model input side, to bring XML labels to it")
      ->check(kInputSizeRange)
      ->capture_default_str();
  cmd->add_option("--duplicates", args->duplicates,
                  "Several rows for one image: refuse, or keep the most-confident (the confidence column, else the "
                  "first row)")
      ->check(CLI::IsMember({name_of(DuplicateRows::kRefuse), name_of(DuplicateRows::kMostConfident)}))
      ->capture_default_str();
  cmd->add_option("--checkpoint", args->checkpoint, "Run folder (its best.ckpt) or ragrasp checkpoint to score");
  cmd->add_option("--data", args->data, "Prepared set for --checkpoint (default: the run's own test images)");
  cmd->add_option("--images", args->images,
                  "With --checkpoint --data: test (the set's test split) or all (every image: a cross-dataset score)")
      ->check(CLI::IsMember({"test", "all"}))
      ->capture_default_str();
  cmd->add_option("--json", args->json, "Write the sweeps as JSON")->required();
  cmd->add_option("--markdown", args->markdown, "Write the sweep tables as Markdown");
  args->flags.add_to(cmd);
  cmd->callback([args] {
    check_output_files({{"--json", args->json}, {"--markdown", args->markdown}}, {{"--predictions", args->predictions},
                                                                                  {"--labels", args->labels},
                                                                                  {"--checkpoint", args->checkpoint},
                                                                                  {"--data", args->data}});
    if (!args->checkpoint.empty()) {
      if (!args->predictions.empty()) throw CLI::ValidationError("give --predictions or --checkpoint, not both");
      EvalOptions options;
      options.inference = args->flags.options();
      options.device = options.inference.device;
      if (args->images == "all" && args->data.empty())
        throw CLI::ValidationError(
            "--images all needs --data (every image of a run's own set includes its training images)");
      const CheckpointEvaluation e = evaluate_checkpoint(args->checkpoint, args->data, options, args->images == "all");
      std::cout << "inference: " << e.engine << "\n";
      report(e.metric, *args,
             fmt::format("{} ({}, epoch {}) on {} of {}", e.checkpoint, e.model, e.epoch, e.images, e.data));
      return;
    }
    if (args->predictions.empty() || args->labels.empty())
      throw CLI::ValidationError("give --predictions and --labels");
    report_predictions(run_predictions_mode(*args), *args);
  });
}

}  // namespace ragrasp::cli
