#pragma once
// K-fold cross-validation (datasets/folds.h) as one command: K training runs of one config on one prepared
// set, run k testing on fold k and choosing its checkpoint on a validation share of its training part, then a
// report of each fold's test accuracy and their mean and standard deviation. The folder:
//   <out_root>/<model>-folds-<n>/folds.json   the plan (config, data, folds, split, seed, validation share)
//                                 config.yaml  the config every fold trains
//                                 fold-<k>/    a run folder each (ragrasp/train/run_folder.h)
//                                 folds.md, folds-result.json   the report, when every fold is done; it names
//                                              each fold by its folder's name, so the folder can move
// A killed cross-validation continues with resume_cross_validation: finished folds are kept, a started one
// resumes from its last.ckpt, the others start.
#include <string>
#include <vector>

#include "datasets/folds.h"
#include "ragrasp/core/config.h"
#include "ragrasp/io/run_record.h"
#include "ragrasp/train/trainer.h"

namespace ragrasp {

struct FoldPlan {
  int folds = 5;
  FoldSplit split = FoldSplit::kImage;
  std::uint64_t seed = kDefaultSplitSeed;  // of the folds and of the validation shares
  double validation_share = 0.1;           // of each fold's training part
};

struct FoldScore {
  std::string run_dir;
  int test_images = 0;
  int best_epoch = 0;
  double best = 0, last = 0;  // mean test accuracy of best.ckpt and last.ckpt (fractions)
};

struct CrossValidationResult {
  std::string dir;
  std::vector<FoldScore> folds;
  double mean = 0, std_dev = 0;  // of the folds' best.ckpt accuracies (sample standard deviation)
  double last_mean = 0, last_std_dev = 0;
};

// `record` names the prepared set and the limits; its fold fields are filled in for each run.
CrossValidationResult cross_validate(const Config& config, RunRecord record, const FoldPlan& plan,
                                     const TrainSettings& settings);

// Whether `dir` is a cross-validation folder (it holds folds.json).
bool is_cross_validation(const std::string& dir);
CrossValidationResult resume_cross_validation(const std::string& dir, const TrainSettings& settings);

}  // namespace ragrasp
