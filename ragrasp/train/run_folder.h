#pragma once
// A training run's folder, runs/<model-name-sanitised>-<n>/, and the files in it:
//   config.yaml     the resolved config the run used (anchors from the data set, CLI overrides applied)
//   dataset.json    the data set's info (datasets/prepare.h)
//   run.json        what else fixes the run's result (data, limits, augmentation): ragrasp/io/run_record.h
//   epochs.csv      one row per epoch (EpochRow), rewritten atomically after each epoch
//   curves.png      loss terms and accuracies against epoch
//   last.ckpt, best.ckpt (ragrasp/io/checkpoint.h)
//   results.md, results.json (ragrasp/report/run_results.h)
//   detections/     test images with their labels and the most confident grasp
#include <string>
#include <vector>

namespace ragrasp {

// Creates <out_root>/<sanitised name>-<n> with the smallest n >= 1 not taken yet, and returns its path.
std::string create_run_folder(const std::string& out_root, const std::string& model_name);

struct EpochRow {
  int epoch = 0;
  double loss = 0, loss_pos = 0, loss_neg = 0, loss_reg = 0;  // means over the epoch's images
  // Fractions, on the images that choose best.ckpt: the validation share, or the test images when there is none.
  double sss_acc = 0, nss_acc = 0, mean_acc = 0;
  double images_per_s = 0;  // training only
  double seconds = 0;       // the whole epoch, testing included
  // The mean accuracy averaged over the ten thresholds of both sensitivity sweeps (ragrasp/core/metric.h), which
  // breaks a tie in mean_acc (best_epoch.h); NaN in a table written before it was recorded.
  double sweeps_acc = 0;
};

extern const char* const kEpochsCsvHeader;  // "epoch,loss,...,seconds,sweeps_acc"

std::string epochs_csv(const std::vector<EpochRow>& rows);
// Throws std::runtime_error naming the file and line when it is missing, has another header or a bad row. A table
// of the previous layout (without sweeps_acc) reads with sweeps_acc NaN, so that an older run resumes.
std::vector<EpochRow> read_epochs_csv(const std::string& path);

// Two panels side by side: the loss and its three terms (log scale), and SSS, NSS and mean accuracy in % on the
// images that choose best.ckpt: the validation images, or the test images of a run without them.
void write_curves_png(const std::string& path, const std::vector<EpochRow>& rows, bool scored_on_test);

}  // namespace ragrasp
