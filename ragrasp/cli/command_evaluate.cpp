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
#include <fmt/ranges.h>  // fmt::join, there from fmt 11
#include <nlohmann/json.hpp>

#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/files.h"
#include "ragrasp/core/metric.h"
#include "ragrasp/eval/evaluator.h"
#include "ragrasp/eval/multi_object_evaluation.h"
#include "ragrasp/eval/predictions_io.h"
#include "ragrasp/report/accuracy_tables.h"

namespace ragrasp::cli {

namespace fs = std::filesystem;

namespace {

struct EvaluateArgs {
  // Stored-predictions mode.
  std::string predictions, labels;
  ImageSize input_size = square_input(kPaperInputSize);
  std::string duplicates = name_of(DuplicateRows::kRefuse);
  // Checkpoint mode: a run folder or a ragrasp checkpoint, on a prepared set.
  std::string checkpoint, data;
  std::string images = "test";
  // Multi-object mode: a checkpoint on the scenes of an NBMOD-layout root.
  std::string multi_object;
  NmsOptions nms;
  InferenceFlags flags;  // how the checkpoint runs
  bool raw_weights = false;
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

// A precision against fp32 on the same images.
struct PrecisionCost {
  SweepResult mean, fp32_mean;     // the subsets' mean (the overall result with one subset)
  int images = 0, same_box = 0;    // images whose most confident grasp is the same anchor box in both
  double max_confidence_diff = 0;  // largest |confidence of that grasp - fp32's| over the images
};

PrecisionCost precision_cost(const CheckpointEvaluation& e, const CheckpointEvaluation& fp32) {
  PrecisionCost c;
  c.mean = e.metric.mean_row(), c.fp32_mean = fp32.metric.mean_row();
  c.images = static_cast<int>(e.best.size());
  for (std::size_t i = 0; i < e.best.size(); ++i) {
    c.same_box += e.best[i].row == fp32.best[i].row;
    c.max_confidence_diff = std::max(c.max_confidence_diff, std::abs(e.best[i].confidence - fp32.best[i].confidence));
  }
  return c;
}

std::string precision_cost_markdown(const PrecisionCost& c, const std::string& precision) {
  return fmt::format(
      "## {0} against fp32 (the same images, the fp32 torchscript path)\n\n"
      "| Precision | Accuracy % | Same top-1 box | Largest confidence difference |\n|---|---|---|---|\n"
      "| fp32 | {1:.1f} | | |\n| {0} | {2:.1f} ({3:+.1f} points) | {4} of {5} ({6:.1f} %) | {7:.4f} |\n\n",
      precision, 100 * c.fp32_mean.accuracy(), 100 * c.mean.accuracy(),
      100 * (c.mean.accuracy() - c.fp32_mean.accuracy()), c.same_box, c.images,
      c.images ? 100.0 * c.same_box / c.images : 0.0, c.max_confidence_diff);
}

nlohmann::ordered_json precision_cost_json(const PrecisionCost& c, const std::string& precision) {
  return {{"precision", precision}, {"accuracy", c.mean.accuracy()}, {"fp32_accuracy", c.fp32_mean.accuracy()},
          {"images", c.images},     {"same_top1_box", c.same_box},   {"max_confidence_diff", c.max_confidence_diff}};
}

// The tables on screen and in --markdown; in --json the sweeps over all images at the top level, each subset's
// under `subsets`, the headline figure (the subsets' mean, docs/method.md §5.1) under `mean`, and `extra`.
void report(const MetricAccumulator& metric, const EvaluateArgs& args, const std::string& source,
            const std::string& notes = "", const nlohmann::ordered_json& extra = nlohmann::ordered_json::object()) {
  const std::string tables = sweeps_markdown(metric);
  std::cout << fmt::format("evaluate: {} images, {}\n{}\n{}", metric.overall().images, source, notes, tables);
  nlohmann::ordered_json json = sweep_json(metric.overall());
  nlohmann::ordered_json subsets = nlohmann::ordered_json::object();
  for (const std::string& s : metric.subsets()) subsets[s] = sweep_json(metric.subset(s));
  json["subsets"] = subsets;
  json["mean"] = sweep_json(metric.mean_row());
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

// The top-N table of a multi-object evaluation, N = 1 .. kMaxTopN.
std::string multi_object_markdown(const MultiObjectResult& r) {
  std::string table =
      "| Top N | Objects found | Object recall % | Grasps correct | Grasp precision % | Scenes complete % |\n"
      "|---|---|---|---|---|---|\n";
  for (int n = 1; n <= kMaxTopN; ++n)
    table += fmt::format("| {} | {} / {} | {:.1f} | {} / {} | {:.1f} | {:.1f} |\n", n, r.objects_found[n - 1],
                         r.objects, 100 * r.object_recall(n), r.grasps_correct[n - 1], r.grasps_returned[n - 1],
                         100 * r.grasp_precision(n), 100 * r.scene_complete(n));
  return table;
}

void run_multi_object_mode(const EvaluateArgs& args) {
  const MultiObjectEvaluation e =
      evaluate_multi_object(args.checkpoint, args.multi_object, args.nms, args.flags.options(args.checkpoint));
  const MultiObjectResult& r = e.result;
  std::cout << "inference: " << e.engine << "\n";
  const std::string source =
      fmt::format("{} ({}, epoch {}) on the multi-object scenes of {}", e.checkpoint, e.model, e.epoch, e.root);
  const std::string notes = fmt::format(
      "{} scenes, {} objects ({} scenes say which object each label belongs to, {} grouped by overlapping labels); "
      "grasps after rotated NMS at IoU {} and {}°; a grasp is correct when it matches a label (angle <= {:g}°, IoU "
      ">= {:.2f}), an object is found when one of the top N matches one of its labels\n\n",
      r.scenes, r.objects, e.scenes_with_ids, e.scenes_grouped, args.nms.iou, args.nms.angle_deg, kAngleThresholdDeg,
      kIouThreshold);
  const std::string table = multi_object_markdown(r);
  std::cout << fmt::format("evaluate: {}\n{}{}", source, notes, table);
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int n = 1; n <= kMaxTopN; ++n)
    rows.push_back({{"top_n", n},
                    {"objects_found", r.objects_found[n - 1]},
                    {"object_recall", r.object_recall(n)},
                    {"grasps_returned", r.grasps_returned[n - 1]},
                    {"grasps_correct", r.grasps_correct[n - 1]},
                    {"grasp_precision", r.grasp_precision(n)},
                    {"scenes_complete", r.scenes_complete[n - 1]},
                    {"scene_complete_share", r.scene_complete(n)}});
  const nlohmann::ordered_json json = {{"checkpoint", e.checkpoint},
                                       {"model", e.model},
                                       {"epoch", e.epoch},
                                       {"root", e.root},
                                       {"scenes", r.scenes},
                                       {"objects", r.objects},
                                       {"scenes_with_object_ids", e.scenes_with_ids},
                                       {"scenes_grouped_by_overlap", e.scenes_grouped},
                                       {"skipped_samples", e.skipped},
                                       {"nms_iou", args.nms.iou},
                                       {"nms_angle_deg", args.nms.angle_deg},
                                       {"top_n", rows}};
  write_file_atomically(args.json, json.dump(1) + "\n");
  if (!args.markdown.empty())
    write_file_atomically(args.markdown, fmt::format("# Multi-object evaluation: {}\n\n{}{}", source, notes, table));
}

// Refuses the flags among `names` that were given: they belong to another of evaluate's modes, which `mode`
// (e.g. "--checkpoint") is not, and would otherwise be dropped without a word.
void refuse_other_modes_flags(const CLI::App& cmd, const std::vector<std::string>& names, const std::string& mode,
                              const std::string& why) {
  std::vector<std::string> given;
  for (const std::string& name : names)
    if (cmd.count(name) > 0) given.push_back(name);
  if (given.empty()) return;
  throw CLI::ValidationError(
      fmt::format("{} {} not for {}: {}", fmt::join(given, ", "), given.size() == 1 ? "is" : "are", mode, why));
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
  add_input_size_option(cmd, args->input_size, "Model input size (N or WxH), to bring XML labels to it")
      ->default_str(input_size_name(args->input_size));
  cmd->add_option("--duplicates", args->duplicates,
                  "Several rows for one image: refuse, or keep the most-confident (the confidence column, else the "
                  "first row)")
      ->check(choice_check<DuplicateRows>())
      ->capture_default_str();
  cmd->add_option("--checkpoint", args->checkpoint, "Run folder (its best.ckpt) or ragrasp checkpoint to score");
  cmd->add_option("--data", args->data, "Prepared set for --checkpoint (default: the run's own test images)");
  cmd->add_option("--images", args->images,
                  "With --checkpoint --data: test (the set's test split) or all (every image: a cross-dataset score)")
      ->check(CLI::IsMember({"test", "all"}))
      ->capture_default_str();
  cmd->add_option("--multi-object", args->multi_object,
                  "With --checkpoint: score its top 1-5 grasps after NMS per object on the multi-object scenes of "
                  "this NBMOD-layout root (img/multi-object, label/multi-object)");
  cmd->add_flag("--raw-weights", args->raw_weights,
                "With --checkpoint: score the raw weights that last.ckpt keeps beside their moving average "
                "(train.ema_decay), not the average; a run folder then means its last.ckpt");
  add_nms_flags(cmd, args->nms);
  cmd->add_option("--json", args->json, "Write the sweeps as JSON")->required();
  cmd->add_option("--markdown", args->markdown, "Write the sweep tables as Markdown");
  args->flags.add_to(cmd);
  cmd->callback([args, cmd] {
    check_output_files({{"--json", args->json}, {"--markdown", args->markdown}},
                       {{"--predictions", args->predictions},
                        {"--labels", args->labels},
                        {"--checkpoint", args->checkpoint},
                        {"--data", args->data},
                        {"--multi-object", args->multi_object}});
    if (!args->multi_object.empty()) {
      if (args->checkpoint.empty()) throw CLI::ValidationError("--multi-object needs --checkpoint");
      refuse_other_modes_flags(*cmd,
                               {"--predictions", "--labels", "--input-size", "--duplicates", "--data", "--images",
                                "--flip-average", "--no-flip-average", "--raw-weights"},
                               "--multi-object", "it reads its own scenes and scores the top grasps after NMS");
      run_multi_object_mode(*args);
      return;
    }
    if (!args->checkpoint.empty()) {
      if (!args->predictions.empty()) throw CLI::ValidationError("give --predictions or --checkpoint, not both");
      refuse_other_modes_flags(*cmd, {"--labels", "--input-size", "--duplicates", "--nms-iou", "--nms-angle"},
                               "--checkpoint",
                               "it scores the most confident box of each image against the image's own labels");
      EvalOptions options;
      options.inference = args->flags.options(args->checkpoint);
      options.flip_average = args->flags.flip_average;
      options.raw_weights = args->raw_weights;
      if (args->images == "all" && args->data.empty())
        throw CLI::ValidationError(
            "--images all needs --data (every image of a run's own set includes its training images)");
      const bool whole_set = args->images == "all";
      const CheckpointEvaluation e = evaluate_checkpoint(args->checkpoint, args->data, options, whole_set);
      std::cout << "inference: " << e.engine << "\n";
      std::string notes;
      nlohmann::ordered_json extra = {{"flip_average", e.flip_average}, {"raw_weights", e.raw_weights}};
      if (e.precision != Precision::kFloat32) {
        // The cost of the narrower numbers: the same images through the fp32 torchscript path.
        EvalOptions reference = options;
        reference.inference.path = InferencePath::kTorchScript;
        reference.inference.precision = Precision::kFloat32;
        const CheckpointEvaluation fp32 = evaluate_checkpoint(args->checkpoint, args->data, reference, whole_set);
        const PrecisionCost cost = precision_cost(e, fp32);
        notes = precision_cost_markdown(cost, name_of(e.precision));
        extra["precision_cost"] = precision_cost_json(cost, name_of(e.precision));
      }
      report(e.metric, *args,
             fmt::format("{} ({}, epoch {}{}) on {} of {}{}", e.checkpoint, e.model, e.epoch,
                         e.raw_weights ? ", its raw weights, not their moving average" : "", e.images, e.data,
                         e.flip_average ? ", each averaged with its three flips" : ""),
             notes, extra);
      return;
    }
    if (args->predictions.empty() || args->labels.empty())
      throw CLI::ValidationError("give --predictions and --labels");
    // Every flag that runs a model: these, and all of the inference flags.
    std::vector<std::string> model_flags{"--data", "--images", "--nms-iou", "--nms-angle", "--raw-weights"};
    model_flags.insert(model_flags.end(), args->flags.names.begin(), args->flags.names.end());
    refuse_other_modes_flags(*cmd, model_flags, "--predictions",
                             "it scores stored boxes and runs no model (these need --checkpoint)");
    report_predictions(run_predictions_mode(*args), *args);
  });
}

}  // namespace ragrasp::cli
