// The built-in scenes rendered straight into a prepared set: every file the same as generating the raw tree
// and preparing it.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "datasets/prepare.h"
#include "datasets/synthetic_set.h"
#include "tiny_nbmod_tree.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::file_bytes;

TEST(SyntheticSet, IsTheGeneratedTreePrepared) {
  const test::TempDir dir("synthetic_set");
  SynthOptions synth;
  synth.seed = 5;
  synth.sss = 3, synth.nss = 6, synth.mos = 2;
  synth.threads = 1;
  generate_synthetic_nbmod(dir / "raw", synth);
  PrepareOptions options;
  options.input_size = ImageSize{96, 64};  // not square, and not the scenes' shape: padding on the right
  options.test_per_subset = 1;
  options.subsets = {"NSS", "SSS", "MOS"};  // another order than the stems'; MOS trains only
  options.draw = 3;
  const PrepareResult from_raw = prepare_dataset(dir / "raw", dir / "from-raw", options);
  synth.threads = 2;
  const PrepareResult direct = prepare_synthetic(synth, dir / "direct", options);

  EXPECT_EQ(direct.report.kept, 11u);
  EXPECT_EQ(direct.split.subsets.at("single-complex").test, from_raw.split.subsets.at("single-complex").test);
  int compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir / "from-raw")) {
    if (!entry.is_regular_file()) continue;
    const fs::path rel = fs::relative(entry.path(), dir / "from-raw");
    const fs::path other = fs::path(dir / "direct") / rel;
    ASSERT_TRUE(fs::is_regular_file(other)) << rel;
    ++compared;
    if (rel == "dataset.json") continue;
    EXPECT_EQ(file_bytes(entry.path()), file_bytes(other)) << rel;
  }
  // 11 images, their depth and labels, split.json, the 3 drawings and dataset.json; nothing else in either.
  EXPECT_EQ(compared, 11 * 3 + 1 + 3 + 1);
  EXPECT_EQ(test::files_in(dir / "direct/images/multi-object"), 2u);
  std::size_t direct_files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir / "direct")) direct_files += entry.is_regular_file();
  EXPECT_EQ(direct_files, static_cast<std::size_t>(compared));

  // dataset.json differs only in its source: the raw tree's folder, or the scenes' seed and counts.
  nlohmann::json a = nlohmann::json::parse(file_bytes(dir / "from-raw/dataset.json"));
  nlohmann::json b = nlohmann::json::parse(file_bytes(dir / "direct/dataset.json"));
  EXPECT_EQ(a.at("source"), dir / "raw");
  EXPECT_EQ(b.at("source"), "synthetic (seed 5: 3 SSS, 6 NSS, 2 MOS)");
  a.erase("source"), b.erase("source");
  EXPECT_EQ(a, b);
  EXPECT_GT(b.at("anchor_w").get<double>(), b.at("anchor_h").get<double>());
}

}  // namespace
}  // namespace ragrasp
