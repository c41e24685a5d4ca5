// ragrasp synth OUT: a synthetic data set in the raw NBMOD layout (img/, depth/, label/).
#include <chrono>
#include <iostream>
#include <memory>

#include <fmt/format.h>

#include "datasets/letterbox.h"
#include "datasets/synth_scenes.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/config.h"

namespace ragrasp::cli {

namespace {

struct SynthArgs {
  std::string out;
  SynthOptions options;
};

void run(const SynthArgs& args) {
  check_output_folder({"out", args.out}, {});
  const SynthOptions& o = args.options;
  if (o.sss < 0 || o.nss < 0 || o.mos < 0) throw std::runtime_error("synth: image counts must not be negative");
  if (o.sss + o.nss + o.mos == 0) throw std::runtime_error("synth: nothing to generate (all counts are 0)");
  const auto start = std::chrono::steady_clock::now();
  const SynthSummary s = generate_synthetic_nbmod(args.out, o);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double scale = letterbox_for({kSynthWidth, kSynthHeight}, square_input(kPaperInputSize)).scale;
  std::cout << fmt::format(
      "synth: {} single-simple, {} single-complex, {} multi-object images, {} fruit, {} grasps; mean w {:.2f} h "
      "{:.2f} px raw, {:.2f} x {:.2f} at {} px; {:.1f} s -> {}\n",
      s.sss, s.nss, s.mos, s.fruits, s.grasps, s.mean_w, s.mean_h, s.mean_w * scale, s.mean_h * scale, kPaperInputSize,
      seconds, args.out);
}

}  // namespace

void add_synth_command(CLI::App& app) {
  auto args = std::make_shared<SynthArgs>();
  // NBMOD's own sizes by default.
  args->options.sss = 13500;
  args->options.nss = 13000;
  args->options.mos = 5000;
  auto* cmd = app.add_subcommand("synth", "Generate a synthetic NBMOD-like data set (raw layout)");
  cmd->add_option("out", args->out, "Output folder")->required();
  cmd->add_option("--sss", args->options.sss, "single-simple images (>= 0)")->check(at_least(0))->capture_default_str();
  cmd->add_option("--nss", args->options.nss, "single-complex images (>= 0)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--mos", args->options.mos, "multi-object images (>= 0)")->check(at_least(0))->capture_default_str();
  cmd->add_option("--seed", args->options.seed, "Every image follows from the seed (>= 0), subset and index")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--threads", args->options.threads, "Threads; 0: OpenMP's default (the files do not depend on it)")
      ->check(in_range(0, max_torch_threads()))
      ->capture_default_str();
  cmd->callback([args] { run(*args); });
}

}  // namespace ragrasp::cli
