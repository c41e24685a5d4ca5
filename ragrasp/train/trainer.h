#pragma once
// The training loop (docs/method.md §3-5): AdamW with the config's settings (the paper's: no schedule), the
// three-term loss with the config's weights, one step per batch (under autocast when train.precision asks),
// the validation images scored after every epoch to choose best.ckpt and the test split once at the end (with the
// weight average when train.ema_decay keeps one), and a run folder (ragrasp/train/run_folder.h) with a checkpoint after
// every epoch. Seeded and repeatable: the initial weights follow from the config's seed, and every epoch (its order,
// augmentations and dropout) from (seed, epoch) alone, so a run killed and resumed from last.ckpt ends with the same
// weights as one that never stopped.
#include <torch/torch.h>

#include <iosfwd>
#include <string>

#include "ragrasp/core/config.h"
#include "ragrasp/io/run_record.h"
#include "ragrasp/report/run_results.h"
#include "ragrasp/runtime/distributed.h"

namespace ragrasp {

// How to run; nothing here changes the result (threads may, in the last bits of reductions).
struct TrainSettings {
  std::string out_root = "runs";
  std::string run_folder;  // a new run goes exactly here (created; must not exist yet); empty: under out_root
  int threads = 0;         // torch's intra-op threads; 0: the hardware's
  int workers = 1;         // data threads
  torch::Device device = torch::kCPU;
  int detection_images = 8;     // test images drawn into detections/ at the end
  std::ostream* log = nullptr;  // progress and summaries; null: std::cout
  bool interactive = false;     // redraw the progress bar in place (a terminal)
  // Data-parallel: this rank's group (ragrasp/train/data_parallel.h). Each rank trains on its share of every
  // global batch (train.batch_size) and scores its share of the evaluation images; rank 0 alone writes the run
  // folder, and its log is the run's. All ranks must be given the same config and data (checked at start), and
  // on --resume the same run folder (a shared file system across machines).
  std::shared_ptr<ProcessGroup> group;
};

struct TrainResult {
  std::string run_dir;
  int epochs = 0;  // completed in all
  int best_epoch = 0;
  double best_accuracy = 0;  // mean of the subsets' accuracies at the headline thresholds
  double images_per_s = 0;   // training speed over the epochs run by this call (0 when none ran)
  RunResults results;        // of best.ckpt, as written to results.md
};

// A new run in a new folder under settings.out_root. The prepared set (record.data) fixes the anchor
// size (its dataset.json overrides the config's) and must be prepared at the config's input size.
TrainResult train_new_run(Config config, const RunRecord& record, const TrainSettings& settings);

// Continues the run in `run_dir` from its last.ckpt (weights, optimiser state, epoch counter) with the
// config and data recorded in the folder, up to `epochs` in all (0: the run's config's; a new count is written to
// its config.yaml once the run has resumed). Throws std::runtime_error naming last.ckpt when it is missing or
// unreadable, and naming the folder when `epochs` is fewer than it has done; neither changes a file.
TrainResult resume_run(const std::string& run_dir, int epochs, const TrainSettings& settings);

}  // namespace ragrasp
