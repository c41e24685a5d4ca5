// Cross-validation through the CLI as a researcher would run it: the preprocessed Cornell crops prepared at 64
// px, two object-wise folds of a tiny model for one epoch each, every fold's checkpoint chosen on validation
// images of its training part, and a report of each fold's test accuracy with their mean and spread. The
// folds' test images are disjoint and together every image; resuming the finished run only reports again.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli_runner.h"
#include "datasets/prepare.h"
#include "ragrasp/io/run_record.h"
#include "ragrasp/io/run_split.h"
#include "ragrasp/report/run_results.h"
#include "test_support.h"
#include "tiny_training_set.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

TEST(CrossValidation, TwoObjectWiseFoldsOfTheCornellCropsEndWithAReport) {
  const std::string dir = test::fresh_temp_dir("cross_validation", "cornell");
  const std::string prepared = dir + "/cornell-64";
  const test::CliRun prepare = test::run_ragrasp("prepare " + test::kTestData + "/realdata/cornell_preprocessed224 " +
                                                 prepared + " --input-size 64");
  ASSERT_EQ(prepare.code, 0) << prepare.output;
  EXPECT_NE(prepare.output.find("(cornell) at 64 px"), std::string::npos) << prepare.output;
  EXPECT_NE(prepare.output.find("38 samples kept, 2 skipped"), std::string::npos) << prepare.output;

  const std::string config = testing::tiny_config(dir, 1);
  const std::string args =
      "train " + config + " --data " + prepared + " --folds 2 --split object --detections 0 --out " + dir + "/runs";
  const test::CliRun run = test::run_ragrasp(args);
  ASSERT_EQ(run.code, 0) << run.output;
  const std::string folds = dir + "/runs/tiny-ragt-3-folds-1";
  EXPECT_NE(run.output.find("train: 2 folds, mean accuracy"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("best.ckpt is chosen on the validation images"), std::string::npos) << run.output;

  const std::string md = test::read_file(folds + "/folds.md");
  for (const char* part : {"# 2-fold cross-validation: TINY-RAGT/3", "object-wise folds (seed 42)",
                           "10 % validation share", "| 1 |", "| 2 |", "**Mean ± std**"})
    EXPECT_NE(md.find(part), std::string::npos) << part << "\n" << md;
  const nlohmann::json result = test::read_json_file(folds + "/folds-result.json");
  ASSERT_EQ(result.at("folds").size(), 2u);

  // Each fold: its record, its test fold scored once for best.ckpt and last.ckpt; together every image, once,
  // and an object (a Cornell source image here) in one fold only.
  const PreparedDataset set = load_prepared(prepared);
  std::map<std::string, int> tested;
  std::map<std::string, std::set<int>> object_folds;
  int test_images = 0;
  for (int k = 1; k <= 2; ++k) {
    const std::string fold = folds + "/fold-" + std::to_string(k);
    const RunRecord record = read_run_record(fold);
    EXPECT_EQ(record.folds, 2);
    EXPECT_EQ(record.fold, k);
    EXPECT_EQ(record.fold_split, "object");
    EXPECT_DOUBLE_EQ(record.validation_share, 0.1);
    const RunResults r = read_results(fold);
    EXPECT_NE(r.selection.find("validation images"), std::string::npos) << r.selection;
    ASSERT_TRUE(r.last.has_value());
    EXPECT_EQ(r.overall.images, result.at("folds")[k - 1].at("test_images").get<int>());
    test_images += r.overall.images;
    const RunSplit split = split_for_run(set, record);
    EXPECT_FALSE(split.validation_is_test);
    for (const PreparedSample& s : split.test) ++tested[s.stem], object_folds[s.object].insert(k);
    for (const PreparedSample& s : split.validation)
      for (const PreparedSample& t : split.test) EXPECT_NE(s.stem, t.stem);
  }
  EXPECT_EQ(test_images, 38);
  EXPECT_EQ(tested.size(), 38u);
  for (const auto& [stem, n] : tested) EXPECT_EQ(n, 1) << stem;
  for (const auto& [object, in] : object_folds) EXPECT_EQ(in.size(), 1u) << object;

  const test::CliRun again = test::run_ragrasp("train --resume " + folds);
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_EQ(again.output.find("epoch 1/1"), std::string::npos) << "trained again:\n" << again.output;
  EXPECT_EQ(test::read_file(folds + "/folds.md"), md);

  // The same model on every image of the set: a cross-dataset score is one command.
  const test::CliRun all = test::run_ragrasp("evaluate --checkpoint " + folds + "/fold-1 --data " + prepared +
                                             " --images all --json " + dir + "/all.json");
  ASSERT_EQ(all.code, 0) << all.output;
  EXPECT_EQ(test::read_json_file(dir + "/all.json").at("images"), 38);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ragrasp
