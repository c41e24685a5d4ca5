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
                               image + " --top-k 20 --json " + json + " --out " + png);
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

// An image of another size is letterboxed in and the boxes mapped back with --original-coords.
TEST(CliDetect, OriginalCoordinatesOfAnotherSize) {
  const char* weights = test::parity_weights();
  if (!weights) GTEST_SKIP() << test::kNoParityWeights;
  // 640x480 with the 416 example scaled into its top-left 640x640 square: the letterbox undoes it exactly.
  cv::Mat example = cv::imread(kData + "/example_sss_000009r_416.png"), big;
  cv::resize(example, big, cv::Size(640, 640), 0, 0, cv::INTER_CUBIC);
  const std::string image = temp("wide.png"), json_model = temp("m.json"), json_image = temp("i.json");
  cv::imwrite(image, big(cv::Rect(0, 0, 640, 480)));
  const std::string base = "detect --config " + kConfigs + "/ragt-3-3.yaml --weights " + weights + " --image " + image +
                           " --top-k 3 --out " + temp("wide_grasps.png");
  ASSERT_EQ(run_ragrasp(base + " --json " + json_model).code, 0);
  ASSERT_EQ(run_ragrasp(base + " --json " + json_image + " --original-coords").code, 0);
  const auto m = read_json_file(json_model)["detections"], i = read_json_file(json_image)["detections"];
  ASSERT_EQ(m.size(), 3u);
  for (size_t n = 0; n < 3; ++n) {
    EXPECT_NEAR(i[n]["cx"].get<double>(), m[n]["cx"].get<double>() / 0.65, 1e-3);
    EXPECT_NEAR(i[n]["w"].get<double>(), m[n]["w"].get<double>() / 0.65, 1e-3);
    EXPECT_DOUBLE_EQ(i[n]["theta"].get<double>(), m[n]["theta"].get<double>());
  }
}

}  // namespace
}  // namespace ragrasp
