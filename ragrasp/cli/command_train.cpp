// ragrasp train CONFIG: trains a model into a run folder (ragrasp/train/trainer.h), or continues one (--resume).
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "datasets/prepare.h"
#include "ragrasp/cli/commands.h"
#include "ragrasp/cli/flags.h"
#include "ragrasp/cli/paths.h"
#include "ragrasp/core/config.h"
#include "ragrasp/report/progress_bar.h"
#include "ragrasp/train/trainer.h"
#include "ragrasp/train/training_data.h"

namespace ragrasp::cli {

namespace {

struct TrainArgs {
  std::string config, data, resume;
  int epochs = 0, input_size = 0, batch_size = 0;
  std::size_t train_limit = 0, test_limit = 0;
  std::string augment = "auto";
  DeviceFlags runtime;
  TrainSettings settings;
};

void run(TrainArgs& args, const CLI::App& cmd) {
  check_output_folder({"--out", args.settings.out_root}, {{"config", args.config}, {"--data", args.data}});
  args.settings.device = args.runtime.apply();
  args.settings.threads = args.runtime.threads;
  args.settings.interactive = stdout_is_terminal();
  TrainResult result;
  if (!args.resume.empty()) {
    // A run's data, limits, sizes and augmentation are fixed when it starts; only its length may change.
    for (const char* fixed : {"--data", "--input-size", "--batch-size", "--train-limit", "--test-limit", "--augment"})
      if (cmd.count(fixed) > 0)
        throw std::runtime_error(fmt::format("train: {} cannot change on --resume (the run folder fixes it)", fixed));
    if (!args.config.empty()) {
      const Config given = load_config(args.config);
      const Config recorded = load_config((std::filesystem::path(args.resume) / "config.yaml").string());
      if (given.model.name != recorded.model.name)
        throw std::runtime_error(fmt::format("train: {} is a run of {}, not of {} ({})", args.resume,
                                             recorded.model.name, given.model.name, args.config));
    }
    result = resume_run(args.resume, args.epochs, args.settings);
  } else {
    Config config = load_config(args.config);
    if (args.epochs > 0) config.train.epochs = args.epochs;
    if (args.input_size > 0) config.model.input_size = args.input_size;
    if (args.batch_size > 0) config.train.batch_size = args.batch_size;
    RunRecord record;
    record.data = resolve_training_data(args.data, config.model.input_size, std::cout);
    record.train_limit = args.train_limit;
    record.test_limit = args.test_limit;
    // A set augmented offline (the authors' 8x) is not augmented again.
    record.augment =
        args.augment == "online" ||
        (args.augment == "auto" &&
         read_dataset_info((std::filesystem::path(record.data) / "dataset.json").string()).augmentation.empty());
    result = train_new_run(config, record, args.settings);
  }
  std::cout << fmt::format("train: {} epochs, best mean accuracy {:.1f}% at epoch {}, {:.2f} training images/s -> {}\n",
                           result.epochs, 100 * result.best_accuracy, result.best_epoch, result.images_per_s,
                           result.run_dir);
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  args->settings.workers = std::thread::hardware_concurrency() > 4 ? 2 : 1;
  auto* cmd = app.add_subcommand("train", "Train a model into a run folder, or continue one");
  cmd->add_option("config", args->config, "Model config (YAML); with --resume optional (the run's is used)");
  cmd->add_option("--data", args->data,
                  "Prepared set, or raw NBMOD tree (prepared into DIR/prepared-<size>); default: synthetic scenes "
                  "in data/synthetic");
  cmd->add_option("--epochs", args->epochs,
                  "Epochs in all, at least 1 (default: the config's); with --resume, extends the run")
      ->check(at_least(1));
  cmd->add_option("--resume", args->resume, "Run folder to continue from its last.ckpt");
  cmd->add_option("--out", args->settings.out_root, "Folder of run folders")->capture_default_str();
  cmd->add_option("--input-size", args->input_size,
                  std::string("Model input side, ") + kInputSizeRule + " (default: the config's)")
      ->check(kInputSizeRange);
  cmd->add_option("--batch-size", args->batch_size, "Images per step, 1 to 4096 (default: the config's)")
      ->check(in_range(1, kMaxBatchSize));
  cmd->add_option("--workers", args->settings.workers, "Threads that load and augment images, 1 to 64")
      ->check(in_range(1, 64))
      ->capture_default_str();
  cmd->add_option("--train-limit", args->train_limit, "At most N training images per subset (0: all)")
      ->check(at_least(0));
  cmd->add_option("--test-limit", args->test_limit, "At most N test images per subset (0: all)")->check(at_least(0));
  args->runtime.add_to(cmd);
  cmd->add_option("--augment", args->augment, "Online augmentation; auto: unless the set was augmented offline")
      ->check(CLI::IsMember({"auto", "online", "none"}))
      ->capture_default_str();
  cmd->add_option("--detections", args->settings.detection_images, "Test images drawn into detections/ (0: none)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->callback([cmd, args] {
    if (args->config.empty() && args->resume.empty()) throw CLI::ValidationError("give a CONFIG or --resume RUN");
    run(*args, *cmd);
  });
}

}  // namespace ragrasp::cli
