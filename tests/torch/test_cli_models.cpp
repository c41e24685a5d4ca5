// `ragrasp info` and `ragrasp detect` run as a user runs them.
#include <gtest/gtest.h>

#include <filesystem>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_runner.h"
#include "parity_weights.h"
#include "test_support.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::read_json_file;
using test::run_ragrasp;

const std::string kData = test::kTestData;
using test::kConfigs;

std::string temp(const std::string& name) { return test::temp_path("cli", name); }

TEST(CliInfo, JsonOfOneModel) {
  const std::string json = temp("info.json");
  const auto run = run_ragrasp("info " + kConfigs + "/ragt-3-3.yaml --json " + json);
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("RAGT-3/3"), std::string::npos);
  const auto info = read_json_file(json);
  EXPECT_EQ(info["model"], "RAGT-3/3");
  EXPECT_EQ(info["parameters"], 17765890);
  EXPECT_LT(info["parameters_used"].get<int64_t>(), 17765890);
  EXPECT_NEAR(info["macs"].get<double>() / 1e9, 8.39, 0.05 * 8.39);
  EXPECT_EQ(info["grid"], nlohmann::json::array({13, 13}));
  EXPECT_EQ(info["anchors"], 3);
  fs::remove(json);
}

TEST(CliInfo, AllPrintsTwentyRows) {
  const auto run = run_ragrasp("info --all --config-dir " + kConfigs);
  ASSERT_EQ(run.code, 0) << run.output;
  int rows = 0;
  for (size_t at = run.output.find("\n| RA"); at != std::string::npos; at = run.output.find("\n| RA", at + 1)) ++rows;
  EXPECT_EQ(rows, 20) << run.output;
}

TEST(CliInfo, BadConfigIsNamed) {
  const auto run = run_ragrasp("info " + kConfigs + "/no-such-model.yaml");
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.output.find("no-such-model.yaml: no such config file"), std::string::npos) << run.output;
}

// The same boxes through the CLI as the authors' code computes (tests/data/ragt33_parity_expected.json).
TEST(CliDetect, ParityThroughTheCli) {
  const char* weights = test::parity_weights();
  if (!weights) GTEST_SKIP() << test::kNoParityWeights;
  const std::string json = temp("detect.json"), png = temp("detect.png");
  const std::string image = kData + "/example_sss_000009r_416.png";
  const auto run = run_ragrasp("detect --config " + kConfigs + "/ragt-3-3.yaml --weights " + weights + " --image " +
                               image + " --max-grasps 20 --min-confidence 0 --no-nms --json " + json + " --out " + png);
  ASSERT_EQ(run.code, 0) << run.output;
  const auto got = read_json_file(json);
  const auto want = read_json_file(kData + "/ragt33_parity_expected.json")["top20"];
  EXPECT_EQ(got["image"], image);
  ASSERT_EQ(got["detections"].size(), 20u);
  const char* fields[] = {"confidence", "cx", "cy", "w", "h", "theta"};
  for (size_t n = 0; n < 20; ++n)
    for (int f = 0; f < 6; ++f)
      EXPECT_NEAR(got["detections"][n][fields[f]].get<double>(), want[n][f].get<double>(), f == 0 ? 1e-5 : 1e-3)
          << "box " << n << " " << fields[f];
  const cv::Mat drawn = cv::imread(png);
  EXPECT_EQ(drawn.cols, 416);
  EXPECT_EQ(drawn.rows, 416);
  fs::remove(json);
  fs::remove(png);
}

// An image of another size is letterboxed in and its grasps come back in its own pixels.
TEST(CliDetect, GraspsOfAnotherSizeAreInItsOwnPixels) {
  const char* weights = test::parity_weights();
  if (!weights) GTEST_SKIP() << test::kNoParityWeights;
  // The 416 example at twice its size, every pixel doubled: the letterbox's area resize gives the model the
  // example's own pixels back, so the grasps must be the example's, doubled.
  const std::string example = kData + "/example_sss_000009r_416.png";
  cv::Mat big;
  cv::resize(cv::imread(example), big, cv::Size(832, 832), 0, 0, cv::INTER_NEAREST);
  const std::string image = temp("big.png"), json_example = temp("e.json"), json_image = temp("i.json");
  cv::imwrite(image, big);
  const std::string flags = " --max-grasps 3 --min-confidence 0 --out " + temp("wide_grasps.png") + " --json ";
  const std::string base = "detect --config " + kConfigs + "/ragt-3-3.yaml --weights " + weights + " --image ";
  ASSERT_EQ(run_ragrasp(base + example + flags + json_example).code, 0);
  ASSERT_EQ(run_ragrasp(base + image + flags + json_image).code, 0);
  const auto e = read_json_file(json_example)["detections"], i = read_json_file(json_image)["detections"];
  ASSERT_EQ(e.size(), 3u);
  ASSERT_EQ(i.size(), 3u);
  EXPECT_EQ(read_json_file(json_image)["image_size"], nlohmann::json::array({832, 832}));
  for (size_t n = 0; n < 3; ++n)
    for (const char* f : {"cx", "cy", "w", "h"})
      EXPECT_NEAR(i[n][f].get<double>(), 2 * e[n][f].get<double>(), 0.01) << "grasp " << n << " " << f;
}

}  // namespace
}  // namespace ragrasp
