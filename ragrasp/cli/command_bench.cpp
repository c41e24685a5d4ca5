// ragrasp bench CONFIG: inference images/s and latency at batch 1 and 8 along the eager, optimised eager and
// TorchScript paths, training images/s, and the data pipeline's cost per image. Prints figures; it is not a
// test and nothing in it fails on time.
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "ragrasp/analysis/benchmark.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"

namespace ragrasp::cli {

namespace {

struct BenchArgs {
  std::string config, weights, json, data;
  std::vector<int> batches = BenchOptions{}.batches;
  std::vector<std::string> paths = BenchOptions{}.paths;
  InferenceFlags flags;
  BenchOptions options;
  bool no_train = false;
};

void run(BenchArgs& args) {
  check_output_files({{"--json", args.json}},
                     {{"config", args.config}, {"--weights", args.weights}, {"--data", args.data}});
  const Config config = load_config(args.config);
  BenchOptions o = args.options;
  bool int8 = args.flags.precision == name_of(Precision::kInt8);
  for (const std::string& p : args.paths)  // names a bad path before any work
    int8 = int8 || parse_bench_path(p).precision == Precision::kInt8;
  // Random weights without --calibrate: the benchmark calibrates on its own synthetic scenes.
  const bool calibrate = int8 && (!args.weights.empty() || !args.flags.calibrate.empty());
  o.inference = args.flags.options(args.weights, /*with_calibration=*/false);
  if (calibrate) o.inference.calibration = calibration_for(args.weights, args.flags.calibrate);
  o.threads = args.flags.runtime.threads;
  o.batches = args.batches;
  o.paths = args.paths;
  for (int b : o.batches)
    if (b < 1 || b > 1024) throw std::invalid_argument(fmt::format("--batches: {} is not a batch size (1 to 1024)", b));
  if (o.max_iterations < o.min_iterations)
    throw std::invalid_argument(
        fmt::format("--max-runs {} is below --min-runs {}", o.max_iterations, o.min_iterations));
  if (args.no_train) o.train_batch = 0;
  o.data = args.data;
  const BenchReport report = run_benchmark(config, args.weights, o, std::cout);
  std::cout << "\n" << bench_table(report);
  if (!args.json.empty()) {
    write_file_atomically(args.json, bench_json(report).dump(1) + "\n");
    std::cout << "written: " << args.json << "\n";
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  auto* cmd = app.add_subcommand("bench", "Inference and training speed of a model on this machine");
  cmd->add_option("config", args->config, "Model config (YAML)")->required();
  cmd->add_option("--weights", args->weights, "Weights to run (default: random; speed does not depend on them)");
  cmd->add_option("--batches", args->batches, "Inference batch sizes")->delimiter(',')->capture_default_str();
  cmd->add_option("--paths", args->paths,
                  "Inference paths: eager-default (LibTorch's own thread count), eager, eager-optimized, torchscript; "
                  "PATH:PRECISION in another precision than --precision (torchscript:int8, torchscript:bf16)")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--seconds", args->options.min_seconds, "Least time per row, after warm-up (>= 0)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--min-runs", args->options.min_iterations, "Least timed runs per row (>= 1)")
      ->check(at_least(1))
      ->capture_default_str();
  cmd->add_option("--max-runs", args->options.max_iterations, "Most timed runs per row (>= 1)")
      ->check(at_least(1))
      ->capture_default_str();
  cmd->add_option("--train-batch", args->options.train_batch, "Batch size of the training measurement (0: none)")
      ->check(in_range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--train-steps", args->options.train_steps, "Timed training steps after two warm-up steps (>= 1)")
      ->check(at_least(1))
      ->capture_default_str();
  cmd->add_flag("--no-train", args->no_train, "Skip the training measurement");
  cmd->add_option("--data", args->data,
                  "Prepared set or raw NBMOD tree for the data pipeline (default: a few synthetic scenes)");
  cmd->add_option("--data-images", args->options.data_images, "Images timed through the data pipeline (>= 0)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--profile", args->options.profile_top,
                  "Profile each path at batch 1 and a training step (its phases too) and list their N largest "
                  "operators (0: no profile)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--peak-size", args->options.peak_size,
                  "Side of the float matrix product that measures this machine's peak GMAC/s, up to 8192 (0: skip)")
      ->check(in_range(0, 8192))
      ->capture_default_str();
  cmd->add_option("--json", args->json, "Write the figures as JSON");
  args->flags.add_to(cmd, /*with_path=*/false);
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
