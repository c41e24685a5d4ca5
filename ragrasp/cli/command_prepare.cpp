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
  PrepareOptions options;
};

void print_summary(const DatasetInfo& info) {
  std::cout << fmt::format("| {:<16} | {:>12} | {:>12} | {:>11} | {:>11} |\n", "subset", "train images", "train grasps",
                           "test images", "test grasps");
  std::cout << "|------------------|--------------|--------------|-------------|-------------|\n";
  for (const auto& [subset, splits] : info.counts) {
    const auto count = [&splits = splits](const char* split) {
      const auto it = splits.find(split);
      return it == splits.end() ? SplitCounts{} : it->second;
    };
    const SplitCounts train = count("train"), test = count("test");
    std::cout << fmt::format("| {:<16} | {:>12} | {:>12} | {:>11} | {:>11} |\n", subset, train.images, train.grasps,
                             test.images, test.grasps);
  }
  std::cout << fmt::format("anchor w {:.3f} h {:.3f} (mean of the training labels, {} px input); {} grasps in all\n",
                           info.anchor_w, info.anchor_h, info.input_size, info.grasps);
}

void run(PrepareArgs& args) {
  check_output_folder({"out", args.out}, {{"raw", args.raw}});
  args.options.policy = parse_choice<BadDataPolicy>(args.on_bad_data, "bad-data policy");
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
  auto* cmd = app.add_subcommand("prepare", "Letterbox a raw NBMOD tree to the model input, split it, compute anchors");
  cmd->add_option("raw", args->raw, "Raw NBMOD root (img/, label/, depth/)")->required();
  cmd->add_option("out", args->out, "Output folder of the prepared set")->required();
  cmd->add_option("--input-size", args->options.input_size, std::string("Model input side, ") + kInputSizeRule)
      ->check(kInputSizeRange)
      ->capture_default_str();
  cmd->add_option("--test-per-subset", args->options.test_per_subset, "Test images per subset, >= 0 (MOS: train only)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "Split seed (>= 0)")->check(at_least(0))->capture_default_str();
  cmd->add_option("--subsets", args->options.subsets, "Subset folders or codes SSS, NSS, MOS, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--on-bad-data", args->on_bad_data, "skip: leave bad samples out; refuse: stop, naming them all")
      ->check(CLI::IsMember({"skip", "refuse"}))
      ->capture_default_str();
  cmd->add_option("--depth-pattern", args->options.depth_pattern,
                  "Depth path under RAW; {subset}, {stem}, {stem_without_r}; empty: no depth")
      ->capture_default_str();
  cmd->add_option("--threads", args->options.threads, "Threads; 0: OpenMP's default (the output does not depend on it)")
      ->check(in_range(0, max_torch_threads()))
      ->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
