// The report writers: a sweep folder with hand-written runs gives the exact tables of the paper's layout
// and a chart of the promised size; a bad model is reported as failed and names its file; Table 2 reads
// bench files; `ragrasp report` does the same from the command line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "cli_runner.h"
#include "error_message.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/report/accuracy_tables.h"
#include "ragrasp/report/model_table.h"
#include "ragrasp/report/run_results.h"
#include "ragrasp/report/sweep_report.h"
#include "test_support.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::run_ragrasp;

using test::kConfigs;

std::string temp_dir(const std::string& name) { return test::fresh_temp_dir("reports", name); }

bool has_line(const std::string& text, const std::string& line) {
  return ("\n" + text).find("\n" + line + "\n") != std::string::npos;
}

// A finished run as the trainer leaves it: results.json through the trainer's own writer and, when
// `with_config`, the resolved config.yaml.
void write_run(const fs::path& dir, const std::string& config, const SweepResult& sss, const SweepResult& nss,
               bool with_config) {
  fs::create_directories(dir);
  const Config c = load_config(kConfigs + "/" + config);
  RunResults r;
  r.model = c.model.name;
  r.run_dir = dir.string();
  r.checkpoint = (dir / "best.ckpt").string();
  r.epoch = 12;
  r.epochs = 30;
  r.sss = sss;
  r.nss = nss;
  r.mean = mean_of_subsets({sss, nss});
  r.overall = r.mean;
  write_results(dir.string(), r);
  if (with_config) write_file_atomically((dir / "config.yaml").string(), config_to_yaml(c));
}

// RAGT-3/3 gets the paper's RAGT-3/3 figures (docs/method.md §5); the others round numbers.
const SweepResult kRagt33Sss = test::sweep_counts(500, {497, 496, 496, 488, 420}, {497, 494, 492, 488, 480});
const SweepResult kRagt33Nss = test::sweep_counts(500, {493, 492, 492, 482, 394}, {493, 490, 488, 484, 475});
const SweepResult kRagt39Sss = test::sweep_counts(500, {490, 485, 480, 470, 400}, {490, 480, 470, 460, 450});
const SweepResult kRagt39Nss = test::sweep_counts(500, {480, 475, 470, 460, 380}, {480, 470, 460, 450, 440});
const SweepResult kRast9Sss = test::sweep_counts(500, {488, 480, 470, 450, 350}, {488, 470, 460, 440, 420});
const SweepResult kRast9Nss = test::sweep_counts(500, {486, 470, 460, 440, 340}, {486, 480, 460, 430, 400});

// A sweep of seven models of two architectures: three done, one failed by the script, one pending, one
// done without results.json and one done with a results.json that does not parse.
std::string mixed_sweep() {
  const std::string dir = temp_dir("mixed");
  write_run(fs::path(dir) / "runs/ragt-3-3-1", "ragt-3-3.yaml", kRagt33Sss, kRagt33Nss, true);
  write_run(fs::path(dir) / "runs/ragt-3-9-1", "ragt-3-9.yaml", kRagt39Sss, kRagt39Nss, false);
  write_run(fs::path(dir) / "runs/rast-9-1", "rast-9.yaml", kRast9Sss, kRast9Nss, true);
  fs::create_directories(fs::path(dir) / "runs/ragt-3-1-1");
  fs::create_directories(fs::path(dir) / "runs/ragt-3-4-1");
  std::ofstream(fs::path(dir) / "runs/ragt-3-4-1/results.json") << "{\"model\": \"RAGT-3/4\", \"sss\": ";
  std::ofstream(fs::path(dir) / "models.tsv")
      << "model\tconfig\tstatus\trun\tseconds\n"
      << "RAGT-3/3\t" << kConfigs << "/ragt-3-3.yaml\tdone\truns/ragt-3-3-1\t4500\n"
      << "RAGT-3/9\t" << kConfigs << "/ragt-3-9.yaml\tdone\truns/ragt-3-9-1\t5400\n"
      << "RAST-9\t" << kConfigs << "/rast-9.yaml\tdone\truns/rast-9-1\t7200\n"
      << "RARA-1\t" << kConfigs << "/rara-1.yaml\tfailed\tout of memory | killed\t60\n"
      << "RAGT-3/15\t" << kConfigs << "/ragt-3-15.yaml\tpending\t\t\n"
      << "RAGT-3/1\t" << kConfigs << "/ragt-3-1.yaml\tdone\truns/ragt-3-1-1\t100\n"
      << "RAGT-3/4\t" << kConfigs << "/ragt-3-4.yaml\tdone\truns/ragt-3-4-1\t-\n";
  return dir;
}

// A line whose run folder holds another model's results is a failed line naming both, not that model's
// figures under this name.
TEST(SweepReport, ALineWithAnotherModelsRunIsFailedByName) {
  const std::string dir = temp_dir("crossed");
  write_run(fs::path(dir) / "runs/rast-9-1", "rast-9.yaml", kRast9Sss, kRast9Nss, true);
  std::ofstream(fs::path(dir) / "models.tsv")
      << "model\tconfig\tstatus\trun\tseconds\n"
      << "RAGT-3/3\t" << kConfigs << "/ragt-3-3.yaml\tdone\truns/rast-9-1\t100\n";
  const auto models = write_sweep_report(dir, {});
  ASSERT_EQ(models.size(), 1u);
  EXPECT_EQ(models[0].status, SweepStatus::kFailed);
  EXPECT_FALSE(models[0].results.has_value());
  EXPECT_NE(models[0].failure.find("results.json: the results of RAST-9, not of RAGT-3/3"), std::string::npos)
      << models[0].failure;
}

TEST(SweepReport, Table3RunsAndChartOfAMixedSweep) {
  const std::string dir = mixed_sweep();
  const auto models = write_sweep_report(dir, {});
  ASSERT_EQ(models.size(), 7u);
  const std::string md = test::read_file(dir + "/report.md");

  EXPECT_TRUE(has_line(md, "# Sweep report: " + fs::path(dir).filename().string())) << md;
  EXPECT_TRUE(has_line(md,
                       "7 models: 3 done, 3 failed, 1 pending. Accuracy of the most confident grasp of each "
                       "test image, correct within 30 deg and at IoU >= 0.25 of some label (docs/method.md §5)."))
      << md;
  const std::string table3 =
      "## Accuracy (the paper's Table 3)\n\n"
      "| Model | SSS (%) | NSS (%) | Mean (%) |\n"
      "|---|---|---|---|\n"
      "| RAGT-3/3 | 99.4 | 98.6 | 99.0 |\n"
      "| RAGT-3/9 | 98.0 | 96.0 | 97.0 |\n"
      "| RAST-9 | 97.6 | 97.2 | 97.4 |\n"
      "| RARA-1 | failed: out of memory \\| killed | | |\n"
      "| RAGT-3/15 | pending | | |\n"
      "| RAGT-3/1 | failed: " +
      dir + "/runs/ragt-3-1-1/results.json: missing (the run did not finish?) | | |\n";
  EXPECT_NE(md.find(table3), std::string::npos) << md;
  // The unparsable file is named, with the parser's own words after it.
  EXPECT_NE(md.find("| RAGT-3/4 | failed: " + dir + "/runs/ragt-3-4-1/results.json: not a results file ("),
            std::string::npos)
      << md;
  const std::string paper =
      "The paper's Table 3 for the models of this sweep that it reports:\n\n"
      "| Model | SSS (%) | NSS (%) | Mean (%) |\n"
      "|---|---|---|---|\n"
      "| RAGT-3/3 | 99.2 | 98.8 | 99.0 |\n"
      "| RAST-9 | 97.6 | 97.2 | 97.4 |\n";
  EXPECT_NE(md.find(paper), std::string::npos) << md;
  EXPECT_TRUE(has_line(md, "![Accuracy against the number of anchors](accuracy_vs_anchors.png)"));
  EXPECT_TRUE(
      has_line(md, "| Model | Config | Anchors | Status | Run | Epochs (best) | Test images SSS / NSS | Hours |"));
  EXPECT_TRUE(has_line(md, "| RAGT-3/3 | " + kConfigs +
                               "/ragt-3-3.yaml | 3 | done | runs/ragt-3-3-1 | 30 (12) | "
                               "500 / 500 | 1.25 |"))
      << md;
  // Without a config.yaml in its run, the anchors come from the tsv's config.
  EXPECT_TRUE(has_line(md, "| RAGT-3/9 | " + kConfigs +
                               "/ragt-3-9.yaml | 9 | done | runs/ragt-3-9-1 | 30 (12) | "
                               "500 / 500 | 1.50 |"))
      << md;
  EXPECT_TRUE(has_line(md, "| RARA-1 | " + kConfigs + "/rara-1.yaml | 1 | failed |  |  |  | 0.02 |")) << md;
  EXPECT_TRUE(has_line(md, "| RAGT-3/15 | " + kConfigs + "/ragt-3-15.yaml | 15 | pending |  |  |  | - |")) << md;
  EXPECT_TRUE(has_line(md, "| RAGT-3/4 | " + kConfigs + "/ragt-3-4.yaml | 4 | failed | runs/ragt-3-4-1 |  |  | - |"))
      << md;
  EXPECT_EQ(md.find("Sensitivity"), std::string::npos);

  // Two architectures: three panels (mean, SSS, NSS) of 640x420.
  const cv::Mat chart = cv::imread(dir + "/accuracy_vs_anchors.png");
  ASSERT_FALSE(chart.empty());
  EXPECT_EQ(chart.cols, 3 * 640);
  EXPECT_EQ(chart.rows, 420);
  fs::remove_all(dir);
}

TEST(SweepReport, SensitivityTablesOfSeveralModels) {
  const std::string dir = mixed_sweep();
  // As in the tsv, sanitised, and one that did not finish.
  write_sweep_report(dir, {"RAGT-3/3", "rast-9", "RARA-1"});
  const std::string md = test::read_file(dir + "/report.md");
  const std::string angle =
      "## Sensitivity to the angle threshold (IoU >= 0.25; the paper's Tables 4 to 7)\n\n"
      "| Model | Subset | 30° | 25° | 20° | 15° | 10° |\n"
      "|---|---|---|---|---|---|---|\n"
      "| RAGT-3/3 | SSS | 99.4 | 99.2 | 99.2 | 97.6 | 84.0 |\n"
      "| | NSS | 98.6 | 98.4 | 98.4 | 96.4 | 78.8 |\n"
      "| | Mean | 99.0 | 98.8 | 98.8 | 97.0 | 81.4 |\n"
      "| RAST-9 | SSS | 97.6 | 96.0 | 94.0 | 90.0 | 70.0 |\n"
      "| | NSS | 97.2 | 94.0 | 92.0 | 88.0 | 68.0 |\n"
      "| | Mean | 97.4 | 95.0 | 93.0 | 89.0 | 69.0 |\n"
      "| RAGT-3/3 (paper) | Mean | 99.0 | 98.8 | 98.8 | 97.0 | 81.4 |\n";
  EXPECT_NE(md.find(angle), std::string::npos) << md;
  const std::string iou =
      "## Sensitivity to the IoU threshold (angle <= 30 deg)\n\n"
      "| Model | Subset | 0.25 | 0.30 | 0.35 | 0.40 | 0.45 |\n"
      "|---|---|---|---|---|---|---|\n"
      "| RAGT-3/3 | SSS | 99.4 | 98.8 | 98.4 | 97.6 | 96.0 |\n"
      "| | NSS | 98.6 | 98.0 | 97.6 | 96.8 | 95.0 |\n"
      "| | Mean | 99.0 | 98.4 | 98.0 | 97.2 | 95.5 |\n"
      "| RAST-9 | SSS | 97.6 | 94.0 | 92.0 | 88.0 | 84.0 |\n"
      "| | NSS | 97.2 | 96.0 | 92.0 | 86.0 | 80.0 |\n"
      "| | Mean | 97.4 | 95.0 | 92.0 | 87.0 | 82.0 |\n"
      "| RAGT-3/3 (paper) | Mean | 99.0 | 98.4 | 98.0 | 97.2 | 95.5 |\n\n"
      "RARA-1: failed, not in these tables.\n";
  EXPECT_NE(md.find(iou), std::string::npos) << md;
  EXPECT_THROW(
      {
        try {
          write_sweep_report(dir, {"RAGT-2/3"});
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("--sensitivity RAGT-2/3: no such model in the sweep"),
                    std::string::npos);
          throw;
        }
      },
      std::runtime_error);
  fs::remove_all(dir);
}

// Lines of the tsv under one name are runs (seeds) of one model: Table 3 gives their mean with the lowest and
// highest, the sensitivity tables and the chart pool their test images, and a run not done yet is counted.
TEST(SweepReport, RunsOfOneModelAreAveraged) {
  const std::string dir = temp_dir("seeds");
  write_run(fs::path(dir) / "runs/a", "ragt-3-3.yaml", kRagt33Sss, kRagt33Nss, true);
  write_run(fs::path(dir) / "runs/b", "ragt-3-3.yaml", kRagt39Sss, kRagt39Nss, true);
  write_run(fs::path(dir) / "runs/c", "ragt-3-9.yaml", kRast9Sss, kRast9Nss, true);
  std::ofstream(fs::path(dir) / "models.tsv") << "model\tconfig\tstatus\trun\tseconds\n"
                                              << "RAGT-3/3\tseed42.yaml\tdone\truns/a\t100\n"
                                              << "RAGT-3/3\tseed7.yaml\tdone\truns/b\t100\n"
                                              << "RAGT-3/9\tseed42.yaml\tdone\truns/c\t100\n"
                                              << "RAGT-3/9\tseed7.yaml\tpending\t\t\n";
  write_sweep_report(dir, {"RAGT-3/3"});
  const std::string md = test::read_file(dir + "/report.md");
  EXPECT_NE(md.find("4 runs of 2 models: 3 done, 0 failed, 1 pending."), std::string::npos) << md;
  // SSS (497 + 490) / 1000, NSS (493 + 480) / 1000; the runs' means 99.0 and 97.0.
  EXPECT_NE(md.find("| Model | SSS (%) | NSS (%) | Mean (%) |\n"
                    "|---|---|---|---|\n"
                    "| RAGT-3/3 (2 runs) | 98.7 (98.0-99.4) | 97.3 (96.0-98.6) | 98.0 (97.0-99.0) |\n"
                    "| RAGT-3/9 (1 of 2 runs: 1 pending) | 97.6 | 97.2 | 97.4 |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| RAGT-3/3 (2 runs) | SSS | 98.7 | 98.1 | 97.6 | 95.8 | 82.0 |\n"
                    "| | NSS | 97.3 | 96.7 | 96.2 | 94.2 | 77.4 |\n"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("A model of several runs: the test images of its runs pooled"), std::string::npos) << md;
  // Both runs of each model are listed.
  EXPECT_TRUE(has_line(md, "| RAGT-3/3 | seed7.yaml | 3 | done | runs/b | 30 (12) | 500 / 500 | 0.03 |")) << md;
  EXPECT_TRUE(has_line(md, "| RAGT-3/9 | seed7.yaml | - | pending |  |  |  | - |")) << md;
  EXPECT_FALSE(cv::imread(dir + "/accuracy_vs_anchors.png").empty());
  fs::remove_all(dir);
}

TEST(SweepReport, OneArchitectureIsOnePanel) {
  const std::string dir = temp_dir("one");
  write_run(fs::path(dir) / "a", "ragt-3-3.yaml", kRagt33Sss, kRagt33Nss, true);
  write_run(fs::path(dir) / "b", "ragt-3-9.yaml", kRagt39Sss, kRagt39Nss, true);
  // Relative to the sweep folder or absolute; no config column.
  std::ofstream(fs::path(dir) / "models.tsv") << "model\tconfig\tstatus\trun\tseconds\n"
                                              << "RAGT-3/3\t\tdone\ta\t\n"
                                              << "RAGT-3/9\t\tdone\t" << dir << "/b\t\n";
  write_sweep_report(dir, {});
  const cv::Mat chart = cv::imread(dir + "/accuracy_vs_anchors.png");
  EXPECT_EQ(chart.cols, 640);
  EXPECT_EQ(chart.rows, 420);
  EXPECT_TRUE(has_line(test::read_file(dir + "/report.md"), "| RAGT-3/9 | 98.0 | 96.0 | 97.0 |"));
  fs::remove_all(dir);
}

std::string error_of(const std::string& dir) {
  try {
    write_sweep_report(dir, {});
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

TEST(SweepReport, BadTsvIsNamed) {
  const std::string dir = temp_dir("bad");
  EXPECT_EQ(error_of(dir), dir + "/models.tsv: cannot open (not a sweep folder?)");
  std::ofstream(dir + "/models.tsv") << "model\tconfig\tstatus\n";
  EXPECT_EQ(error_of(dir), dir + "/models.tsv:1: expected the header model<TAB>config<TAB>status<TAB>run<TAB>seconds");
  std::ofstream(dir + "/models.tsv") << "model\tconfig\tstatus\trun\tseconds\nRAGT-3/3\tc.yaml\trunning\tr\t1\n";
  EXPECT_EQ(error_of(dir), dir + "/models.tsv:2: status 'running', expected done, failed or pending");
  std::ofstream(dir + "/models.tsv") << "model\tconfig\tstatus\trun\tseconds\n\nRAGT-3/3\tc.yaml\tdone\n";
  EXPECT_EQ(error_of(dir), dir + "/models.tsv:3: 3 tab-separated fields, expected 5");
  std::ofstream(dir + "/models.tsv") << "model\tconfig\tstatus\trun\tseconds\nRAGT-3/3\tc.yaml\tdone\tr\tsoon\n";
  EXPECT_EQ(error_of(dir), dir + "/models.tsv:2: seconds 'soon' is not a number >= 0");
  for (const char* seconds : {"nan", "inf", "-5"}) {
    std::ofstream(dir + "/models.tsv") << "model\tconfig\tstatus\trun\tseconds\nRAGT-3/3\tc.yaml\tdone\tr\t" << seconds
                                       << "\n";
    EXPECT_EQ(error_of(dir), dir + "/models.tsv:2: seconds '" + seconds + "' is not a number >= 0");
  }
  EXPECT_FALSE(fs::exists(dir + "/report.md"));
  fs::remove_all(dir);
}

// A models.tsv saved with Windows line endings reads as the same table, its header included.
TEST(SweepReport, ATsvWithWindowsLineEndingsReads) {
  const std::string dir = temp_dir("crlf");
  write_run(fs::path(dir) / "a", "ragt-3-3.yaml", kRagt33Sss, kRagt33Nss, true);
  std::ofstream(fs::path(dir) / "models.tsv") << "model\tconfig\tstatus\trun\tseconds\r\n"
                                              << "RAGT-3/3\t\tdone\ta\t100\r\n";
  EXPECT_EQ(error_of(dir), "no error");
  EXPECT_NE(test::read_file(dir + "/report.md").find("1 model: 1 done, 0 failed, 0 pending."), std::string::npos);
  fs::remove_all(dir);
}

// results.json holds fractions: a percentage or a negative count is named, not printed as 9700 %.
TEST(RunResults, ASweepOutsideItsRangesIsRefused) {
  const SweepResult ok = test::sweep_counts(200, {190, 185, 180, 170, 150}, {190, 180, 170, 160, 150});
  nlohmann::json json = sweep_json(ok);
  EXPECT_EQ(sweep_from_json(json).angle_correct, ok.angle_correct);
  const auto refusal = [](const nlohmann::json& j) {
    return test::runtime_error_of([&] { sweep_from_json(j); }, "no error");
  };
  nlohmann::json percent = json;
  percent["angle_sweep"]["30"] = 95.0;
  EXPECT_EQ(refusal(percent), "not a sweep result ('angle_sweep' holds 95, not a fraction from 0 to 1)");
  nlohmann::json negative = json;
  negative["images"] = -1;
  EXPECT_EQ(refusal(negative), "not a sweep result ('images' is -1)");
}

ModelTableRow row(const std::string& model, int64_t parameters, int64_t conv_macs, int64_t linear_macs,
                  std::optional<BenchBest> bench) {
  return {model, parameters, conv_macs + linear_macs, square_input(416), std::move(bench)};
}

TEST(ModelTable, Table2RowsWithAndWithoutBench) {
  const std::string dir = temp_dir("bench");
  const std::string bench = dir + "/ragt-3-3.json";
  std::ofstream(bench) << R"({"model": "RAGT-3/3", "input": 416, "device": "cpu", "rows": [
    {"path": "eager", "batch": 1, "images_per_s": 10.5, "latency_ms_p50": 95, "latency_ms_p95": 99},
    {"path": "torchscript", "batch": 1, "images_per_s": 12.34, "latency_ms_p50": 81, "latency_ms_p95": 90},
    {"path": "torchscript", "batch": 8, "images_per_s": 30.0, "latency_ms_p50": 260, "latency_ms_p95": 270}],
    "train_images_per_s": 2.5, "data_ms_per_image": 4.0})";
  const auto best = read_bench_best(bench, "RAGT-3/3");
  ASSERT_TRUE(best.has_value());
  EXPECT_EQ(best->path, "torchscript");
  EXPECT_DOUBLE_EQ(best->images_per_s, 12.34);

  const std::string md = model_table_markdown({row("RAGT-3/3", 17765890, 8000000000, 390000000, best),
                                               row("RAGT-3/1", 17740000, 7990000000, 390000000, std::nullopt)});
  EXPECT_EQ(md,
            "Parameters as PyTorch counts them; GMACs of one forward pass at the config's input size (416 px), "
            "counted as the paper's thop does; images/s: the fastest path of `ragrasp bench` at batch 1 on this "
            "machine. The paper measured on an NVIDIA A40.\n\n"
            "| Model | Parameters (M) | GMACs | Images/s | Measured with | Paper parameters (M) | Paper GMACs | "
            "Paper images/s (A40) |\n"
            "|---|---|---|---|---|---|---|---|\n"
            "| RAGT-3/3 | 17.77 | 8.39 | 12.3 | torchscript, 416 px, cpu | 17.77 | 8.39 | 742.4 |\n"
            "| RAGT-3/1 | 17.74 | 8.38 | - | - | | | |\n");

  // No batch-1 row: no speed. Another model's file, or one that does not parse: an error naming it.
  std::ofstream(bench)
      << R"({"model": "RAGT-3/3", "input": 416, "rows": [{"path": "eager", "batch": 8, "images_per_s": 3}]})";
  EXPECT_FALSE(read_bench_best(bench, "RAGT-3/3").has_value());
  try {
    read_bench_best(bench, "RAST-9");
    ADD_FAILURE() << "another model's bench was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), bench + ": the bench of RAGT-3/3, not of RAST-9");
  }
  std::ofstream(bench) << R"({"model": "RAGT-3/3", "rows": [)";
  try {
    read_bench_best(bench, "RAGT-3/3");
    ADD_FAILURE() << "a broken bench file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(bench + ": not a ragrasp bench file (", 0), 0u) << e.what();
  }
  fs::remove_all(dir);
}

TEST(CliReport, SweepFromTheCommandLine) {
  const std::string dir = mixed_sweep();
  const auto run = run_ragrasp("report sweep " + dir + " --sensitivity RAGT-3/3 --sensitivity RAGT-3/9");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("RARA-1       failed   out of memory | killed"), std::string::npos) << run.output;
  const std::string md = test::read_file(dir + "/report.md");
  EXPECT_TRUE(has_line(md, "| RAGT-3/9 | SSS | 98.0 | 97.0 | 96.0 | 94.0 | 80.0 |")) << md;
  EXPECT_TRUE(fs::exists(dir + "/accuracy_vs_anchors.png"));

  const auto missing = run_ragrasp("report sweep " + dir + "/nothing");
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.output.find(dir + "/nothing/models.tsv: cannot open"), std::string::npos) << missing.output;
  fs::remove_all(dir);
}

TEST(CliReport, ModelsOfAConfigFolderWithBench) {
  const std::string dir = temp_dir("models");
  fs::create_directories(dir + "/configs");
  fs::create_directories(dir + "/bench");
  for (const char* name : {"ragt-3-3", "rara-3"})
    std::ofstream(dir + "/configs/" + name + ".yaml") << "base: " << kConfigs << "/" << name << ".yaml\n";
  std::ofstream(dir + "/bench/ragt-3-3.json")
      << R"({"model": "RAGT-3/3", "input": 224, "rows": [{"path": "eager", "batch": 1, "images_per_s": 20.04}]})";
  const auto run = run_ragrasp("report models --config-dir " + dir + "/configs --bench " + dir + "/bench --out " + dir +
                               "/table2.md");
  ASSERT_EQ(run.code, 0) << run.output;
  const std::string md = test::read_file(dir + "/table2.md");
  // The paper's order: RARA before RAGT-3. RAGT-3/3 has the authors' 17,765,890 parameters.
  const auto rara = md.find("\n| RARA-3 | "), ragt = md.find("\n| RAGT-3/3 | 17.77 | ");
  ASSERT_NE(rara, std::string::npos) << md;
  ASSERT_NE(ragt, std::string::npos) << md;
  EXPECT_LT(rara, ragt);
  EXPECT_NE(md.find(" | 20.0 | eager, 224 px | 17.77 | 8.39 | 742.4 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find(" | - | - | 17.96 | 13.45 | 815.2 |\n"), std::string::npos) << md;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ragrasp
