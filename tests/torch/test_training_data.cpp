// The built-in data of `ragrasp train` without --data: synthetic scenes generated with each subset's own
// count, prepared once, reused while the counts stay, made anew when they change.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <iterator>
#include <sstream>
#include <utility>

#include "ragrasp/training_data.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

// Training and test images of one subset in a prepared set's dataset.json.
std::pair<int, int> counts(const std::string& prepared, const std::string& subset) {
  std::ifstream in(fs::path(prepared) / "dataset.json");
  const auto c = nlohmann::json::parse(in).at("counts").at(subset);
  return {c.at("train").at("images").get<int>(), c.at("test").at("images").get<int>()};
}

std::size_t files_in(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(TrainingData, SyntheticDefaultHasEachSubsetsCountAndIsMadeOnce) {
  const fs::path root = fs::temp_directory_path() / "ragrasp_training_data_test";
  fs::remove_all(root);
  SyntheticDefault synthetic;
  synthetic.root = (root / "synthetic").string();
  synthetic.sss_images = 3;
  synthetic.nss_images = 5;
  synthetic.test_per_subset = 1;
  synthetic.seed = 7;

  std::ostringstream first;
  const std::string prepared = resolve_training_data("", 64, first, synthetic);
  EXPECT_EQ(fs::path(prepared), fs::path(synthetic.root) / "prepared-64");
  EXPECT_NE(first.str().find("generating 3 SSS + 5 NSS"), std::string::npos) << first.str();
  EXPECT_EQ(files_in(fs::path(synthetic.root) / "img" / "single-simple"), 3u);
  EXPECT_EQ(files_in(fs::path(synthetic.root) / "img" / "single-complex"), 5u);
  EXPECT_EQ(counts(prepared, "single-simple"), std::make_pair(2, 1));
  EXPECT_EQ(counts(prepared, "single-complex"), std::make_pair(4, 1));

  std::ostringstream again;
  EXPECT_EQ(resolve_training_data("", 64, again, synthetic), prepared);
  EXPECT_EQ(again.str().find("generating"), std::string::npos) << again.str();
  EXPECT_NE(again.str().find("prepared earlier"), std::string::npos) << again.str();

  // Other counts: the old scenes go, so that they cannot mix with the new ones.
  synthetic.nss_images = 4;
  std::ostringstream changed;
  EXPECT_EQ(resolve_training_data("", 64, changed, synthetic), prepared);
  EXPECT_NE(changed.str().find("generating 3 SSS + 4 NSS"), std::string::npos) << changed.str();
  EXPECT_EQ(files_in(fs::path(synthetic.root) / "img" / "single-complex"), 4u);
  EXPECT_EQ(counts(prepared, "single-complex"), std::make_pair(3, 1));
  fs::remove_all(root);
}

}  // namespace
}  // namespace ragrasp
