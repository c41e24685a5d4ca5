#pragma once
// The images a run trains on, picks its checkpoint on, and is tested on, as its run.json says
// (ragrasp/io/run_record.h): the prepared set's own split, or a fold of the whole set; then, with a
// validation share, a seeded share of the training images held out for choosing best.ckpt, so that the test
// images are scored only at the end.
#include <string>
#include <vector>

#include "datasets/prepare.h"
#include "ragrasp/io/run_record.h"

namespace ragrasp {

struct RunSplit {
  std::vector<PreparedSample> train, validation, test;
  bool validation_is_test = false;  // no validation share: the test images choose the checkpoint
  std::string selection;            // what chose the checkpoint, as results.md says it
};

// Throws std::runtime_error naming the set when a part comes out empty, and std::invalid_argument for an
// impossible fold plan (more folds than images or objects).
RunSplit split_for_run(const PreparedDataset& set, const RunRecord& record);

}  // namespace ragrasp
