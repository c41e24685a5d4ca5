// run.json: what a run records beside its config reads back as written, and a bad fold plan is named with
// the file and the key.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "error_message.h"
#include "ragrasp/io/run_record.h"
#include "test_support.h"

namespace ragrasp {
namespace {

// The message of the std::runtime_error that reading a run.json of `json` throws (empty when none is thrown).
std::string record_error(const std::string& dir, const std::string& json) {
  std::ofstream(dir + "/run.json") << json;
  return test::runtime_error_of([&] { read_run_record(dir); });
}

TEST(RunRecord, FoldsReadBackAsWritten) {
  const std::string dir = test::fresh_temp_dir("run_record", "folds");
  RunRecord written;
  written.data = dir;
  written.folds = 5, written.fold = 2, written.fold_split = "object";
  write_run_record(dir, written);
  const RunRecord read = read_run_record(dir);
  EXPECT_EQ(read.folds, 5);
  EXPECT_EQ(read.fold, 2);
  EXPECT_EQ(read.fold_split, "object");
}

TEST(RunRecord, ABadFoldPlanNamesTheFileAndTheKey) {
  const std::string dir = test::fresh_temp_dir("run_record", "bad");
  const std::string path = dir + "/run.json";
  const std::string head = R"({"data": "/d", "train_limit": 0, "test_limit": 0, "augment": true, )";
  const struct {
    std::string fields, key;
  } cases[] = {{R"("folds": -1, "fold": 0)", "'folds'"},
               {R"("folds": 1, "fold": 1)", "'folds'"},
               {R"("folds": 5, "fold": 0)", "'fold'"},
               {R"("folds": 5, "fold": 6)", "'fold'"},
               {R"("fold": 2)", "'fold'"},
               {R"("folds": 5, "fold": 1, "fold_split": "random")", "'fold_split'"},
               {R"("validation_share": 1.5)", "'validation_share'"},
               {R"("validation_share": -0.5)", "'validation_share'"}};
  for (const auto& c : cases) {
    const std::string what = record_error(dir, head + c.fields + "}");
    EXPECT_NE(what.find(path + ": " + c.key), std::string::npos) << c.fields << ": " << what;
  }
  EXPECT_EQ(record_error(dir, head + R"("folds": 5, "fold": 5, "fold_split": "image"})"), "");
  EXPECT_EQ(record_error(dir, head + R"("validation_share": -1})"), "");  // the prepared validation split
}

}  // namespace
}  // namespace ragrasp
