// The built-in data of `ragrasp train` without --data: synthetic scenes with each subset's own count, rendered
// into a prepared set once per input size, reused while the counts stay, made anew when they change.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../base/tiny_nbmod_tree.h"
#include "datasets/prepare.h"
#include "ragrasp/train/training_data.h"

namespace ragrasp {
namespace {

using test::files_in;

using Counts = std::pair<std::size_t, std::size_t>;  // training and test images

// Training and test images of one subset of a prepared set.
Counts counts(const std::string& prepared, const std::string& subset) {
  const auto& c = read_dataset_info(prepared + "/dataset.json").counts.at(subset);
  return {c.at("train").images, c.at("test").images};
}

// A small built-in default under `dir`, one test image per subset.
SyntheticDefault small_default(const test::TempDir& dir, int sss, int nss) {
  SyntheticDefault synthetic;
  synthetic.root = dir / "synthetic";
  synthetic.sss_images = sss;
  synthetic.nss_images = nss;
  synthetic.test_per_subset = 1;
  synthetic.seed = 7;
  return synthetic;
}

TEST(TrainingData, SyntheticDefaultHasEachSubsetsCountAndIsMadeOnce) {
  const test::TempDir dir("training_data");
  SyntheticDefault synthetic = small_default(dir, 3, 5);

  std::ostringstream first;
  const std::string prepared = resolve_training_data("", square_input(64), first, synthetic);
  EXPECT_EQ(prepared, dir / "synthetic/prepared-64");
  EXPECT_NE(first.str().find("generating 3 SSS + 5 NSS synthetic NBMOD scenes at 64 px"), std::string::npos)
      << first.str();
  EXPECT_EQ(files_in(dir / "synthetic/prepared-64/images/single-simple"), 3u);
  EXPECT_EQ(files_in(dir / "synthetic/prepared-64/images/single-complex"), 5u);
  EXPECT_FALSE(std::filesystem::exists(dir / "synthetic/img"));  // no raw tree between
  // (train, test): 3 SSS = 1 test + 1 validation + 1 train, 5 NSS = 1 test + 1 validation + 3 train.
  EXPECT_EQ(counts(prepared, "single-simple"), Counts(1, 1));
  EXPECT_EQ(counts(prepared, "single-complex"), Counts(3, 1));

  std::ostringstream again;
  EXPECT_EQ(resolve_training_data("", square_input(64), again, synthetic), prepared);
  EXPECT_EQ(again.str().find("generating"), std::string::npos) << again.str();
  EXPECT_NE(again.str().find("prepared earlier"), std::string::npos) << again.str();

  // Another input size: the same scenes, rendered again at that size beside the first set.
  std::ostringstream other_size;
  const std::string wide = resolve_training_data("", ImageSize{96, 64}, other_size, synthetic);
  EXPECT_EQ(wide, dir / "synthetic/prepared-96x64");
  EXPECT_NE(other_size.str().find("generating 3 SSS + 5 NSS synthetic NBMOD scenes at 96x64 px"), std::string::npos)
      << other_size.str();
  EXPECT_EQ(test::file_bytes(prepared + "/split.json"), test::file_bytes(wide + "/split.json"));
  EXPECT_TRUE(std::filesystem::is_regular_file(prepared + "/dataset.json"));

  // Other counts: the old scenes go, every size of them, so that they cannot mix with the new ones.
  synthetic.nss_images = 4;
  std::ostringstream changed;
  EXPECT_EQ(resolve_training_data("", square_input(64), changed, synthetic), prepared);
  EXPECT_NE(changed.str().find("generating 3 SSS + 4 NSS"), std::string::npos) << changed.str();
  EXPECT_EQ(files_in(dir / "synthetic/prepared-64/images/single-complex"), 4u);
  EXPECT_EQ(counts(prepared, "single-complex"), Counts(2, 1));
  EXPECT_FALSE(std::filesystem::exists(wide));

  // A set that a killed run left without its dataset.json is made again.
  std::filesystem::remove(prepared + "/dataset.json");
  std::ostringstream resumed;
  EXPECT_EQ(resolve_training_data("", square_input(64), resumed, synthetic), prepared);
  EXPECT_NE(resumed.str().find("generating 3 SSS + 4 NSS"), std::string::npos) << resumed.str();
  EXPECT_EQ(counts(prepared, "single-complex"), Counts(2, 1));
}

// The ranks of a data-parallel job on one machine resolve the same default at once: one generates and prepares,
// the others wait for it and find the set ready.
TEST(TrainingData, ProcessesResolvingAtOnceMakeTheSetOnce) {
  const test::TempDir dir("training_data_at_once");
  const SyntheticDefault synthetic = small_default(dir, 6, 6);
  std::vector<std::ostringstream> logs(3);
  std::vector<std::string> results(3), errors(3);
  std::vector<std::thread> ranks;
  for (int r = 0; r < 3; ++r)
    ranks.emplace_back([&, r] {
      try {
        results[r] = resolve_training_data("", square_input(64), logs[r], synthetic);
      } catch (const std::exception& e) {
        errors[r] = e.what();
      }
    });
  for (auto& t : ranks) t.join();
  int generated = 0;
  for (int r = 0; r < 3; ++r) {
    EXPECT_EQ(errors[r], "") << r;
    EXPECT_EQ(results[r], dir / "synthetic/prepared-64") << r;
    generated += logs[r].str().find("generating") != std::string::npos;
  }
  EXPECT_EQ(generated, 1);
  EXPECT_EQ(files_in(dir / "synthetic/prepared-64/images/single-complex"), 6u);
  EXPECT_EQ(counts(results[0], "single-complex"), Counts(4, 1));
}

}  // namespace
}  // namespace ragrasp
