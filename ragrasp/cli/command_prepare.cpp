// ragrasp prepare RAW OUT: raw NBMOD tree -> letterboxed, model-space set with its seeded split.
#include <chrono>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "datasets/prepare.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"

namespace ragrasp::cli {

namespace {

struct PrepareArgs {
  std::string raw, out;
  std::string on_bad_data = "skip";
  std::string format = "auto";
  PrepareOptions options;
};

// Cornell and Jacquard have no fixed test split: without --test-per-subset, a tenth of the images.
constexpr double kDefaultTestShare = 0.1;

void print_summary(const DatasetInfo& info) {
  std::cout << fmt::format("| {:<16} | {:>12} | {:>12} | {:>17} | {:>11} | {:>11} |\n", "subset", "train images",
                           "train grasps", "validation images", "test images", "test grasps");
  std::cout << "|------------------|--------------|--------------|-------------------|-------------|-------------|\n";
  for (const auto& [subset, splits] : info.counts) {
    const auto count = [&splits = splits](const char* split) {
      const auto it = splits.find(split);
      return it == splits.end() ? SplitCounts{} : it->second;
    };
    const SplitCounts train = count("train"), validation = count("validation"), test = count("test");
    std::cout << fmt::format("| {:<16} | {:>12} | {:>12} | {:>17} | {:>11} | {:>11} |\n", subset, train.images,
                             train.grasps, validation.images, test.images, test.grasps);
  }
  std::cout << fmt::format("anchor w {:.3f} h {:.3f} (mean of the training labels, {} px input); {} grasps in all\n",
                           info.anchor_w, info.anchor_h, input_size_name(info.input_size), info.grasps);
}

void run(PrepareArgs& args, const CLI::App& cmd) {
  check_output_folder({"out", args.out}, {{"raw", args.raw}});
  args.options.policy = parse_choice<BadDataPolicy>(args.on_bad_data, "bad-data policy");
  args.options.format =
      args.format == "auto" ? detect_format(args.raw) : parse_choice<GraspSetFormat>(args.format, "--format");
  if (*args.options.format != GraspSetFormat::kNbmod && cmd.count("--test-per-subset") == 0 &&
      cmd.count("--test-share") == 0)
    args.options.test_share = kDefaultTestShare;
  std::cout << fmt::format("prepare: {} ({}) at {} px\n", args.raw, name_of(*args.options.format),
                           input_size_name(args.options.input_size));
  const auto start = std::chrono::steady_clock::now();
  // Under refuse, bad data makes prepare_dataset throw with the whole report in its message.
  const PrepareResult result = prepare_dataset(args.raw, args.out, args.options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "bad data: " << result.report.format();
  print_summary(result.info);
  std::cout << fmt::format("prepare: {:.1f} s -> {}\n", seconds, args.out);
}

}  // namespace

void add_prepare_command(CLI::App& app) {
  auto args = std::make_shared<PrepareArgs>();
  auto* cmd = app.add_subcommand(
      "prepare", "Letterbox a raw NBMOD, Cornell or Jacquard tree to the model input, split it, compute anchors");
  cmd->add_option("raw", args->raw, "Raw data set root (NBMOD: img/, label/, depth/; Cornell; Jacquard)")->required();
  cmd->add_option("--format", args->format, "nbmod, cornell or jacquard; auto: detected from the tree")
      ->check(choice_check<GraspSetFormat>({"auto"}))
      ->capture_default_str();
  cmd->add_option("out", args->out, "Output folder of the prepared set")->required();
  add_input_size_option(cmd, args->options.input_size, std::string("Model input size, ") + kInputSizeRule)
      ->default_str(input_size_name(args->options.input_size));
  cmd->add_option("--test-per-subset", args->options.test_per_subset, "Test images per subset, >= 0 (MOS: train only)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option(
         "--test-share", args->options.test_share,
         fmt::format("The test images as this share of each subset instead (Cornell, Jacquard: {:g} by default)",
                     kDefaultTestShare))
      ->check(in_range(0, 0.99));
  cmd->add_option("--validation-share", args->options.validation_share,
                  "Of each subset's non-test images, the share held out as validation (chooses best.ckpt)")
      ->check(in_range(0, 0.99))
      ->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "Split seed (>= 0)")->check(at_least(0))->capture_default_str();
  cmd->add_option("--subsets", args->options.subsets, "Subset folders or codes SSS, NSS, MOS, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--on-bad-data", args->on_bad_data, "skip: leave bad samples out; refuse: stop, naming them all")
      ->check(choice_check<BadDataPolicy>())
      ->capture_default_str();
  cmd->add_option("--depth-pattern", args->options.depth_pattern,
                  "Depth path under RAW; {subset}, {stem}, {stem_without_r}; empty: no depth")
      ->capture_default_str();
  cmd->add_option("--draw", args->options.draw,
                  "Draw so many prepared images with their labels into OUT/labels-drawn/ (0: none)")
      ->check(in_range(0, 1000))
      ->capture_default_str();
  cmd->add_option("--threads", args->options.threads, "Threads; 0: OpenMP's default (the output does not depend on it)")
      ->check(in_range(0, max_torch_threads()))
      ->capture_default_str();
  cmd->callback([cmd, args] { run(*args, *cmd); });
}

}  // namespace ragrasp::cli
