#pragma once
// run.json in a run folder: the data set and the choices of the CLI that a run's result depends on beside
// its config. The trainer writes it and reads it back on --resume; evaluate --checkpoint RUN reads it to find
// the run's own test images.
#include <cstddef>
#include <cstdint>
#include <string>

#include "datasets/folds.h"
#include "datasets/split.h"

namespace ragrasp {

inline constexpr double kPreparedValidation = -1;

struct RunRecord {
  std::string data;                             // the prepared set, an absolute path
  std::size_t train_limit = 0, test_limit = 0;  // images per subset; 0: all
  bool augment = true;                          // online augmentation of the training images
  // Cross-validation (datasets/folds.h): with folds > 0 the run tests on fold `fold` (1-based) of `folds` of
  // the whole set, split by `fold_split` (image or object), and trains on the others.
  int folds = 0, fold = 0;
  std::string fold_split = name_of(FoldSplit::kImage);
  // What picks best.ckpt (ragrasp/io/run_split.h). kPreparedValidation: the prepared split's validation
  // images (a set without them: kDefaultValidationShare of its training part); > 0: this share of the set's
  // non-test images (of the fold's training part in a cross-validation), seeded by split_seed; 0: the test
  // images (runs from before validation splits; their results say so).
  double validation_share = kPreparedValidation;
  std::uint64_t split_seed = kDefaultSplitSeed;  // of the folds and of the validation share
  // Why the run trains in another precision than its config asked for (ragrasp/runtime/mixed_precision.h:
  // precision_for); empty when it does not.
  std::string precision_fallback;
  // How the weights started: from scratch with model.init, or model.pretrained's file and what it held.
  std::string weights_start;
};

void write_run_record(const std::string& run_dir, const RunRecord& record);
// Throws std::runtime_error naming the file when it is missing or incomplete, and the file and key for a fold plan
// that cannot be (folds 1 or below 0, a fold outside 1 to folds, an unknown fold_split).
RunRecord read_run_record(const std::string& run_dir);

}  // namespace ragrasp
