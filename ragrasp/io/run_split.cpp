#include "ragrasp/io/run_split.h"

#include <fmt/format.h>

#include <stdexcept>

#include "datasets/folds.h"
#include "ragrasp/io/grasp_batches.h"

namespace ragrasp {

namespace {

std::string sample_name(const PreparedSample& s) { return s.subset + "/" + s.stem; }

// Moves a seeded share of `train` into `validation`.
void hold_out(std::vector<PreparedSample>& train, std::vector<PreparedSample>& validation, double share,
              std::uint64_t seed) {
  std::vector<std::string> names;
  for (const PreparedSample& s : train) names.push_back(sample_name(s));
  const std::vector<std::size_t> held = pick_share(names, share, seed);
  std::vector<PreparedSample> kept;
  std::size_t next = 0;
  for (std::size_t i = 0; i < train.size(); ++i) {
    const bool held_out = next < held.size() && held[next] == i;
    (held_out ? validation : kept).push_back(train[i]);
    next += held_out;
  }
  train = std::move(kept);
}

}  // namespace

RunSplit split_for_run(const PreparedDataset& set, const RunRecord& record) {
  RunSplit out;
  std::vector<PreparedSample> train, test;
  double carve = record.validation_share;  // > 0: the share of `train` to hold out
  if (record.folds > 0) {
    const std::vector<PreparedSample> all = set.all();
    std::vector<std::string> names, objects;
    for (const PreparedSample& s : all) names.push_back(sample_name(s)), objects.push_back(s.object);
    const std::vector<int> fold = assign_folds(
        names, objects, record.folds, parse_choice<FoldSplit>(record.fold_split, "fold split"), record.split_seed);
    for (std::size_t i = 0; i < all.size(); ++i) (fold[i] == record.fold - 1 ? test : train).push_back(all[i]);
    // A fold holds out its validation share from its own training part (cross_validate records the plan's): the
    // set's prepared lists mean nothing there.
    if (carve <= 0)
      throw std::runtime_error(fmt::format(
          "{}: fold {} of {} records no validation share (run.json's validation_share is {}): a fold needs one",
          record.data, record.fold, record.folds, record.validation_share));
  } else {
    train = set.train;
    test = set.test;
    // An explicit share is carved from all the set's non-test images.
    if (carve > 0) train.insert(train.end(), set.validation.begin(), set.validation.end());
  }
  train = first_per_subset(train, record.train_limit);
  test = first_per_subset(test, record.test_limit);
  if (carve < 0 && !set.validation.empty()) {
    out.train = std::move(train);
    out.validation = set.validation;
    out.selection =
        fmt::format("the validation images of the prepared split ({}, a {:g} % share), never the test images",
                    out.validation.size(), 100 * set.split.validation_share);
  } else if (carve < 0) {
    out.train = std::move(train);
    hold_out(out.train, out.validation, kDefaultValidationShare, record.split_seed);
    out.selection = fmt::format(
        "validation images carved from the training part ({}, a {:g} % share seeded {}), never the test images: the "
        "set's split.json is an older two-way split without validation lists",
        out.validation.size(), 100 * kDefaultValidationShare, record.split_seed);
  } else if (carve > 0) {
    out.train = std::move(train);
    hold_out(out.train, out.validation, carve, record.split_seed);
    out.selection =
        fmt::format("the validation images ({} of the training part, a {:g} % share seeded {}), never the test images",
                    out.validation.size(), 100 * carve, record.split_seed);
  } else {
    out.train = std::move(train);
    out.validation = test;
    out.validation_is_test = true;
    out.selection = "the test images themselves (a run from before validation splits): an optimistic choice";
  }
  out.test = std::move(test);
  const std::string where =
      record.folds > 0 ? fmt::format("{} (fold {} of {})", set.root, record.fold, record.folds) : set.root;
  if (out.train.empty()) throw std::runtime_error(fmt::format("{}: no training images", where));
  if (out.test.empty()) throw std::runtime_error(fmt::format("{}: no test images", where));
  if (out.validation.empty()) throw std::runtime_error(fmt::format("{}: no validation images", where));
  return out;
}

}  // namespace ragrasp
