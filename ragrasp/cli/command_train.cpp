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
#include "ragrasp/runtime/device.h"
#include "ragrasp/runtime/distributed.h"
#include "ragrasp/runtime/launcher.h"
#include "ragrasp/train/cross_validation.h"
#include "ragrasp/train/trainer.h"
#include "ragrasp/train/training_data.h"

namespace ragrasp::cli {

namespace {

struct TrainArgs {
  std::string config, data, resume;
  int epochs = 0, batch_size = 0;
  ImageSize input_size;  // 0 x 0: the config's
  std::size_t train_limit = 0, test_limit = 0;
  std::string augment = "auto";
  int folds = 0;
  std::string split = name_of(FoldPlan{}.split);
  std::uint64_t split_seed = kDefaultSplitSeed;
  double validation_share = kPreparedValidation;
  std::string pretrained;
  DeviceFlags runtime;
  TrainSettings settings;
  LaunchPlan launch;
  int dist_timeout_s = kDefaultDistributedTimeoutS;
  std::string dist_backend = name_of(CollectiveBackend::kAuto);
};

// Discards what the ranks other than 0 would print: their errors still reach stderr.
struct NullBuffer : std::streambuf {
  int overflow(int c) override { return c; }
};

// Joins the data-parallel job this process is a rank of (the environment names it: a launcher set it): its
// threads default to the cores shared among the machine's ranks, a GPU rank takes its local GPU, and the ranks
// other than 0 print only errors.
void join_job(TrainArgs& args, const CLI::App& cmd, const RankPlace& place, std::ostream& quiet) {
  if (cmd.count("--threads") == 0) args.settings.threads = std::max(1, hardware_threads() / place.local_world_size);
  if (args.settings.device.is_cuda())
    args.settings.device = torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(place.local_rank));
  args.settings.group = ProcessGroup::join(place, std::chrono::seconds(args.dist_timeout_s), args.settings.device,
                                           parse_choice<CollectiveBackend>(args.dist_backend, "--dist-backend"));
  if (place.rank != 0) {
    args.settings.log = &quiet;
    args.settings.interactive = false;
  }
}

// A cross-validation runs its folds one after another in one process, whether it starts or resumes.
void refuse_ranks_for_folds(const TrainSettings& settings) {
  if (settings.group)
    throw std::runtime_error("train: --folds runs its folds one after another in one process: drop the ranks");
}

void print_cross_validation(const CrossValidationResult& r) {
  for (std::size_t i = 0; i < r.folds.size(); ++i)
    std::cout << fmt::format("fold {}: {} test images, best.ckpt (epoch {}) {:.1f}%, last.ckpt {:.1f}% -> {}\n", i + 1,
                             r.folds[i].test_images, r.folds[i].best_epoch, 100 * r.folds[i].best,
                             100 * r.folds[i].last, r.folds[i].run_dir);
  std::cout << fmt::format("train: {} folds, mean accuracy {:.1f}% +- {:.1f} (last.ckpt {:.1f}% +- {:.1f}) -> {}\n",
                           r.folds.size(), 100 * r.mean, 100 * r.std_dev, 100 * r.last_mean, 100 * r.last_std_dev,
                           r.dir + "/folds.md");
}

void run(TrainArgs& args, const CLI::App& cmd) {
  check_output_folder({"--out", args.settings.out_root}, {{"config", args.config}, {"--data", args.data}});
  // --nproc-per-node / --nnodes ask this process to launch the ranks, unless it is one that was launched.
  const std::optional<RankPlace> place = rank_place_from_environment();
  const bool launches =
      std::getenv(kLaunchedRankVariable) == nullptr && (args.launch.nproc_per_node > 1 || args.launch.nnodes > 1);
  if (launches && place)
    throw std::runtime_error(
        "train: the environment already names a data-parallel job (WORLD_SIZE or SLURM_NTASKS): an outside "
        "launcher starts the ranks, so drop --nproc-per-node / --nnodes");
  if (launches) {
    if (!distributed_available()) throw DistributedError(kNoDistributedBackend);
    args.launch.timeout = std::chrono::seconds(args.dist_timeout_s);
    std::cout << std::flush;
    std::exit(launch_local_ranks(args.launch));
  }
  args.settings.device = args.runtime.apply();
  args.settings.threads = args.runtime.threads;
  args.settings.interactive = stdout_is_terminal();
  NullBuffer discard;
  std::ostream quiet(&discard);
  if (place) join_job(args, cmd, *place, quiet);
  std::ostream& out = args.settings.log ? *args.settings.log : std::cout;
  TrainResult result;
  if (!args.resume.empty()) {
    // A run's data, limits, sizes and augmentation are fixed when it starts; only its length may change.
    for (const char* fixed : {"--data", "--input-size", "--batch-size", "--train-limit", "--test-limit", "--augment",
                              "--folds", "--split", "--split-seed", "--validation-share", "--pretrained"})
      if (cmd.count(fixed) > 0)
        throw std::runtime_error(fmt::format("train: {} cannot change on --resume (the run folder fixes it)", fixed));
    if (!args.config.empty()) {
      const Config given = load_config(args.config);
      const Config recorded = load_config((std::filesystem::path(args.resume) / "config.yaml").string());
      if (given.model.name != recorded.model.name)
        throw std::runtime_error(fmt::format("train: {} is a run of {}, not of {} ({})", args.resume,
                                             recorded.model.name, given.model.name, args.config));
    }
    if (is_cross_validation(args.resume)) {
      refuse_ranks_for_folds(args.settings);
      if (cmd.count("--epochs") > 0)
        throw std::runtime_error("train: --epochs cannot change on --resume of a cross-validation");
      print_cross_validation(resume_cross_validation(args.resume, args.settings));
      return;
    }
    result = resume_run(args.resume, args.epochs, args.settings);
  } else {
    Config config = load_config(args.config);
    if (args.epochs > 0) config.train.epochs = args.epochs;
    if (args.input_size.width > 0) config.model.input_size = args.input_size;
    if (args.batch_size > 0) config.train.batch_size = args.batch_size;
    if (!args.pretrained.empty()) config.model.pretrained = args.pretrained;
    RunRecord record;
    record.data = resolve_training_data(args.data, config.model.input_size, out);
    record.train_limit = args.train_limit;
    record.test_limit = args.test_limit;
    // A set augmented offline (the authors' 8x) is not augmented again.
    record.augment =
        args.augment == "online" ||
        (args.augment == "auto" &&
         read_dataset_info((std::filesystem::path(record.data) / "dataset.json").string()).augmentation.empty());
    record.validation_share = args.validation_share;
    record.split_seed = args.split_seed;
    if (args.folds > 0) {
      refuse_ranks_for_folds(args.settings);
      FoldPlan plan;
      plan.folds = args.folds;
      plan.split = parse_choice<FoldSplit>(args.split, "--split");
      plan.seed = args.split_seed;
      if (cmd.count("--validation-share") > 0) plan.validation_share = args.validation_share;
      print_cross_validation(cross_validate(config, record, plan, args.settings));
      return;
    }
    result = train_new_run(config, record, args.settings);
  }
  out << fmt::format("train: {} epochs, best mean accuracy {:.1f}% at epoch {}, {:.2f} training images/s -> {}\n",
                     result.epochs, 100 * result.best_accuracy, result.best_epoch, result.images_per_s, result.run_dir);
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
                  "Epochs in all, at least 1 (default: the config's); with --resume, extends the run (fewer "
                  "than it has done are refused)")
      ->check(at_least(1));
  cmd->add_option("--resume", args->resume, "Run folder to continue from its last.ckpt");
  cmd->add_option("--out", args->settings.out_root, "Folder of run folders")->capture_default_str();
  add_input_size_option(cmd, args->input_size,
                        std::string("Model input size, ") + kInputSizeRule + " (default: the config's)");
  cmd->add_option("--batch-size", args->batch_size,
                  fmt::format("Images per step, 1 to {} (default: the config's)", kMaxBatchSize))
      ->check(in_range(1, kMaxBatchSize));
  cmd->add_option("--workers", args->settings.workers, "Threads that load and augment images, 1 to 64")
      ->check(in_range(1, 64))
      ->capture_default_str();
  CLI::Option* folds =
      cmd->add_option("--folds", args->folds,
                      "K-fold cross-validation over the whole prepared set: K runs, each tested on one fold, K from 2 "
                      "to 100")
          ->check(in_range(2, 100));
  cmd->add_option("--split", args->split,
                  "How --folds splits: image (shuffled images) or object (an object's images stay together)")
      ->check(choice_check<FoldSplit>())
      ->needs(folds)
      ->capture_default_str();
  cmd->add_option("--split-seed", args->split_seed, "Seed of the folds and of the validation share (>= 0)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--validation-share", args->validation_share,
                  "Choose best.ckpt on this share of the set's non-test images instead of the prepared validation "
                  "split (--folds: of each fold's training part, " +
                      fmt::format("{}", FoldPlan{}.validation_share) + " by default)")
      ->check(in_range(0.001, 0.5));
  cmd->add_option("--pretrained", args->pretrained,
                  "Start the backbone from Apple's ImageNet MobileViT-S checkpoint (sets model.pretrained)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--train-limit", args->train_limit, "At most N training images per subset (0: all)")
      ->check(at_least(0));
  cmd->add_option("--test-limit", args->test_limit, "At most N test images per subset (0: all)")->check(at_least(0));
  args->runtime.add_to(cmd);
  cmd->add_option("--augment", args->augment, "Online augmentation; auto: unless the set was augmented offline")
      ->check(CLI::IsMember({"auto", "online", "none"}))
      ->capture_default_str();
  cmd->add_option("--nproc-per-node", args->launch.nproc_per_node,
                  "Data-parallel ranks to start on this machine, 1 to 64 (each trains on its share of every batch)")
      ->check(in_range(1, 64))
      ->capture_default_str();
  cmd->add_option("--nnodes", args->launch.nnodes, "Machines in the job, 1 to 1024 (each runs this command)")
      ->check(in_range(1, 1024))
      ->capture_default_str();
  cmd->add_option("--node-rank", args->launch.node_rank, "This machine's place among --nnodes, from 0")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->add_option("--master-addr", args->launch.master_addr, "Address of the machine of rank 0")->capture_default_str();
  cmd->add_option("--master-port", args->launch.master_port,
                  fmt::format("Port of rank 0's rendezvous, 1 to 65535 (default: a free one; with --nnodes, {})",
                              kDefaultMasterPort))
      ->check(in_range(1, 65535));
  cmd->add_option("--dist-timeout", args->dist_timeout_s,
                  "Seconds a rank waits for its peers before it stops and names the missing one, 5 to 86400")
      ->check(in_range(5, 86400))
      ->capture_default_str();
  cmd->add_option("--dist-backend", args->dist_backend,
                  "What carries the ranks' collectives; auto: shared memory when every rank is on this machine's "
                  "CPU, else gloo (NCCL for GPU ranks where LibTorch has it)")
      ->check(choice_check<CollectiveBackend>())
      ->capture_default_str();
  cmd->add_option("--detections", args->settings.detection_images, "Test images drawn into detections/ (0: none)")
      ->check(at_least(0))
      ->capture_default_str();
  cmd->callback([cmd, args] {
    if (args->config.empty() && args->resume.empty()) throw CLI::ValidationError("give a CONFIG or --resume RUN");
    if (args->launch.node_rank >= args->launch.nnodes) throw CLI::ValidationError("--node-rank must be below --nnodes");
    if (args->launch.nnodes > 1 && args->launch.master_port == 0) args->launch.master_port = kDefaultMasterPort;
    run(*args, *cmd);
  });
}

}  // namespace ragrasp::cli
