// ragrasp augment PREPARED OUT: the authors' offline 8x training set (docs/method.md §2).
#include <chrono>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "datasets/augment.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"

namespace ragrasp::cli {

namespace {

struct AugmentArgs {
  std::string prepared, out;
  AugmentConfig config;  // the default steps: every one of the seven transforms once per image
  int threads = 0;
};

void run(const AugmentArgs& args) {
  check_output_folder({"out", args.out}, {{"prepared", args.prepared}});
  const auto start = std::chrono::steady_clock::now();
  const OfflineAugmentResult r = augment_offline(args.prepared, args.out, args.config, args.threads);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::size_t test = 0;
  for (const auto& [subset, s] : r.split.subsets) test += s.test.size();
  std::cout << fmt::format(
      "augment: {} training images ({}x, originals included), {} test images copied; anchor w {:.3f} h {:.3f}; "
      "{:.1f} s -> {}\n",
      r.train_images, args.config.steps.size() + 1, test, r.info.anchor_w, r.info.anchor_h, seconds, args.out);
}

}  // namespace

void add_augment_command(CLI::App& app) {
  auto args = std::make_shared<AugmentArgs>();
  auto* cmd = app.add_subcommand("augment", "Write the offline 8x augmented copy of a prepared set");
  cmd->add_option("prepared", args->prepared, "Prepared set (from ragrasp prepare)")->required();
  cmd->add_option("out", args->out, "Output folder of the augmented set")->required();
  cmd->add_option("--seed", args->config.seed, "Seed of the PCA lighting and noise draws (>= 0)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Threads; 0: OpenMP's default (the output does not depend on it)")
      ->check(in_range(0, max_torch_threads()))
      ->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
