#pragma once
// A training run's folder, runs/<model-name-sanitised>-<n>/, and the files in it:
//   config.yaml     the resolved config the run used (anchors from the data set, CLI overrides applied)
//   dataset.json    the data set's info (datasets/prepare.h)
//   run.json        what else fixes the run's result (data, limits, augmentation), read back on --resume
//   epochs.csv      one row per epoch (EpochRow), rewritten atomically after each epoch
//   curves.png      loss terms and accuracies against epoch
//   last.ckpt, best.ckpt, results.md, results.json, detections/
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ragrasp/config.h"
#include "ragrasp/metric.h"

namespace ragrasp {

// "RAGT-3/3" -> "ragt-3-3": lower case, every run of other characters than letters and digits one '-'.
std::string sanitise_model_name(const std::string& name);

// Creates <out_root>/<sanitised name>-<n> with the smallest n >= 1 not taken yet, and returns its path.
std::string create_run_folder(const std::string& out_root, const std::string& model_name);

struct EpochRow {
  int epoch = 0;
  double loss = 0, loss_pos = 0, loss_neg = 0, loss_reg = 0;  // means over the epoch's images
  double sss_acc = 0, nss_acc = 0, mean_acc = 0;              // test accuracy as fractions
  double images_per_s = 0;                                    // training only
  double seconds = 0;                                         // the whole epoch, testing included
};

extern const char* const kEpochsCsvHeader;  // "epoch,loss,...,seconds"

std::string epochs_csv(const std::vector<EpochRow>& rows);
// Throws std::runtime_error naming the file and line when it is missing, has another header or a bad row.
std::vector<EpochRow> read_epochs_csv(const std::string& path);

// Two panels side by side: the loss and its three terms (log scale), and SSS, NSS and mean accuracy in %.
void write_curves_png(const std::string& path, const std::vector<EpochRow>& rows);

// The config as YAML that load_config reads back to the same values (no base file, every key written).
std::string resolved_config_yaml(const Config& config);

// run.json: the data set (an absolute path) and the choices of the CLI that the result depends on.
struct RunRecord {
  std::string data;
  std::size_t train_limit = 0, test_limit = 0;  // images per subset; 0: all
  bool augment = true;                          // online augmentation of the training images
};

void write_run_record(const std::string& run_dir, const RunRecord& record);
// Throws std::runtime_error naming the file when it is missing or incomplete.
RunRecord read_run_record(const std::string& run_dir);

// What a run's results.md and results.json say.
struct RunResults {
  std::string model, run_dir, checkpoint;  // the checkpoint evaluated (best.ckpt)
  int epoch = 0;                           // its epoch
  int epochs = 0;                          // epochs trained in all
  SweepResult sss, nss, mean, overall;
  nlohmann::ordered_json training;  // anything else worth recording (anchors, speed, data)
};

// results.md (the paper's accuracy table and both sensitivity sweeps) and results.json, atomically.
void write_results(const std::string& run_dir, const RunResults& results);

}  // namespace ragrasp
