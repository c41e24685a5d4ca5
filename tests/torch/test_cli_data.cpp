// The data verbs of the ragrasp executable, run as a user runs them: synth -> prepare -> augment,
// prepare's bad-data policies, evaluate against the stored case, and the errors they report.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "../base/tiny_nbmod_tree.h"
#include "cli_runner.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::CliRun;
using test::files_in;
using test::TempDir;

TEST(CliData, SynthThenPrepareThenAugment) {
  TempDir dir("cli_synth");
  const std::string raw = dir / "raw", prepared = dir / "prepared", augmented = dir / "augmented";

  const CliRun synth = test::run_ragrasp(fmt::format("synth {} --sss 4 --nss 4 --mos 2 --seed 7 --threads 2", raw));
  ASSERT_EQ(synth.code, 0) << synth.output;
  EXPECT_NE(synth.output.find("synth: 4 single-simple, 4 single-complex, 2 multi-object images"), std::string::npos)
      << synth.output;
  EXPECT_NE(synth.output.find("at 416"), std::string::npos) << synth.output;
  // Stems number the images across subsets.
  for (const char* f : {"img/single-simple/000000r.png", "label/single-simple/000003r.xml",
                        "depth/single-complex/000004d.png", "img/multi-object/000009r.png"})
    EXPECT_TRUE(fs::is_regular_file(dir / ("raw/" + std::string(f)))) << f;
  EXPECT_EQ(files_in(dir / "raw/img/single-complex"), 4u);

  const CliRun prepare = test::run_ragrasp(fmt::format(
      "prepare {} {} --test-per-subset 1 --subsets SSS,NSS,MOS --on-bad-data refuse --threads 2", raw, prepared));
  ASSERT_EQ(prepare.code, 0) << prepare.output;
  EXPECT_NE(prepare.output.find("10 samples kept, 0 skipped, 0 problems"), std::string::npos) << prepare.output;
  EXPECT_NE(prepare.output.find("anchor w"), std::string::npos) << prepare.output;
  const nlohmann::json info = test::read_json_file(prepared + "/dataset.json");
  EXPECT_EQ(info.at("input_size"), 416);
  EXPECT_GT(info.at("anchor_w").get<double>(), info.at("anchor_h").get<double>());
  EXPECT_GT(info.at("anchor_h").get<double>(), 0.0);
  EXPECT_TRUE(info.at("skipped").empty());
  const nlohmann::json& counts = info.at("counts");
  for (const char* subset : {"single-simple", "single-complex"}) {  // 4 each: 1 test, 1 validation, 2 train
    EXPECT_EQ(counts.at(subset).at("train").at("images"), 2) << subset;
    EXPECT_EQ(counts.at(subset).at("validation").at("images"), 1) << subset;
    EXPECT_EQ(counts.at(subset).at("test").at("images"), 1) << subset;
  }
  EXPECT_EQ(counts.at("multi-object").at("train").at("images"), 2);
  EXPECT_FALSE(counts.at("multi-object").contains("test"));
  EXPECT_TRUE(fs::is_regular_file(prepared + "/split.json"));
  EXPECT_EQ(files_in(prepared + "/labels/single-simple"), 4u);
  const cv::Mat image = cv::imread(prepared + "/images/multi-object/000008r.png", cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.rows, 416);
  EXPECT_EQ(image.cols, 416);

  const CliRun augment = test::run_ragrasp(fmt::format("augment {} {} --seed 3 --threads 2", prepared, augmented));
  ASSERT_EQ(augment.code, 0) << augment.output;
  EXPECT_NE(augment.output.find("augment: 48 training images (8x"), std::string::npos) << augment.output;
  const nlohmann::json aug = test::read_json_file(augmented + "/dataset.json");
  EXPECT_EQ(aug.at("counts").at("single-simple").at("train").at("images"), 16);
  EXPECT_EQ(aug.at("counts").at("single-simple").at("validation").at("images"), 1);
  EXPECT_EQ(aug.at("counts").at("single-simple").at("test").at("images"), 1);
  EXPECT_DOUBLE_EQ(aug.at("anchor_w").get<double>(), info.at("anchor_w").get<double>());
  EXPECT_EQ(files_in(augmented + "/images/single-complex"), 2u * 8 + 1 + 1);
}

TEST(CliData, PrepareRefusesOrSkipsACorruptImage) {
  TempDir dir("cli_bad");
  const std::string raw = dir / "raw";
  for (const char* stem : {"000001r", "000002r", "000003r"})
    test::write_sample(raw, "single-simple", stem, {{100, 120, 80, 20, 0.5}});
  const std::string corrupt = raw + "/img/single-simple/000002r.png";
  test::write_text(corrupt, "not a png");
  const std::string options = "--subsets single-simple --test-per-subset 1 --threads 1";

  const CliRun refuse =
      test::run_ragrasp(fmt::format("prepare {} {} {} --on-bad-data refuse", raw, dir / "refused", options));
  EXPECT_EQ(refuse.code, 1) << refuse.output;
  // The detected format first, then the refusal.
  EXPECT_EQ(
      refuse.output.rfind(fmt::format("prepare: {} (nbmod) at 416 px\nragrasp: NBMOD tree {}: refusing", raw, raw), 0),
      0u)
      << refuse.output;
  EXPECT_NE(refuse.output.find(corrupt), std::string::npos) << refuse.output;
  EXPECT_FALSE(fs::exists(dir / "refused/dataset.json"));

  const CliRun skip =
      test::run_ragrasp(fmt::format("prepare {} {} {} --on-bad-data skip", raw, dir / "skipped", options));
  ASSERT_EQ(skip.code, 0) << skip.output;
  EXPECT_NE(skip.output.find("2 samples kept, 1 skipped, 1 problems"), std::string::npos) << skip.output;
  EXPECT_NE(skip.output.find(corrupt), std::string::npos) << skip.output;
  const nlohmann::json info = test::read_json_file(dir / "skipped/dataset.json");
  ASSERT_EQ(info.at("skipped").size(), 1u);
  EXPECT_EQ(info.at("skipped")[0].at("file"), corrupt);
}

// The sweeps of `expected`, and every labelled image scored from one row each.
void expect_same_sweeps(const nlohmann::json& got, const nlohmann::json& expected) {
  ASSERT_EQ(got.size(), 9u) << got.dump();
  // One subset (the case's images lie in no subset folder): the headline figure is all images.
  EXPECT_EQ(got.at("subsets"), nlohmann::json::object());
  EXPECT_EQ(got.at("mean").at("angle_sweep"), got.at("angle_sweep"));
  EXPECT_EQ(got.at("images"), expected.at("images"));
  EXPECT_EQ(got.at("rows"), expected.at("images"));
  EXPECT_EQ(got.at("dropped_rows"), 0);
  EXPECT_EQ(got.at("missing"), 0);
  EXPECT_EQ(got.at("missing_images"), nlohmann::json::array());
  for (const char* sweep : {"angle_sweep", "iou_sweep"}) {
    ASSERT_EQ(got.at(sweep).size(), expected.at(sweep).size()) << sweep;
    for (const auto& [key, value] : expected.at(sweep).items())
      EXPECT_NEAR(got.at(sweep).at(key).get<double>(), value.get<double>(), 1e-9) << sweep << " " << key;
  }
}

TEST(CliData, EvaluateReproducesTheStoredCase) {
  TempDir dir("cli_eval");
  const std::string eval_case = std::string(RAGRASP_TEST_DATA) + "/eval_case";
  const nlohmann::json expected = test::read_json_file(eval_case + "/expected.json");
  for (const char* labels : {"labels_txt", "labels_xml"}) {
    const std::string json = dir / (std::string(labels) + ".json"), markdown = dir / (std::string(labels) + ".md");
    const CliRun run =
        test::run_ragrasp(fmt::format("evaluate --predictions {0}/predictions.csv --labels {0}/{1} --json {2} "
                                      "--markdown {3}",
                                      eval_case, labels, json, markdown));
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_NE(run.output.find("evaluate: 200 images"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("| All | 200 | 78.0 | 77.0 | 75.0 | 71.5 | 67.5 |"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("| All | 200 | 78.0 | 74.0 | 71.5 | 69.0 | 65.0 |"), std::string::npos) << run.output;
    expect_same_sweeps(test::read_json_file(json), expected);
    std::ifstream md(markdown);
    const std::string text(std::istreambuf_iterator<char>(md), {});
    EXPECT_NE(text.find("## IoU sweep"), std::string::npos) << text;
  }
}

TEST(CliData, EvaluateNamesTheFileAndTheProblem) {
  TempDir dir("cli_eval_errors");
  const std::string eval_case = std::string(RAGRASP_TEST_DATA) + "/eval_case";
  const std::string missing = dir / "no_such_labels";
  const CliRun no_labels = test::run_ragrasp(fmt::format(
      "evaluate --predictions {}/predictions.csv --labels {} --json {}", eval_case, missing, dir / "out.json"));
  EXPECT_EQ(no_labels.code, 1);
  EXPECT_EQ(no_labels.output, fmt::format("ragrasp: {}: no such labels folder\n", missing));
  EXPECT_FALSE(fs::exists(dir / "out.json"));

  const std::string csv = dir / "bad.csv";
  test::write_text(csv, "image,cx,cy,w,h,theta_deg\n000001r,1,2,3\n");
  const CliRun bad_csv = test::run_ragrasp(
      fmt::format("evaluate --predictions {} --labels {}/labels_txt --json {}", csv, eval_case, dir / "out.json"));
  EXPECT_EQ(bad_csv.code, 1);
  EXPECT_NE(bad_csv.output.find(csv + ": line 2: expected 6 fields, got 4"), std::string::npos) << bad_csv.output;
}

}  // namespace
}  // namespace ragrasp
