// The training loop on a tiny synthetic set at 64 px: the loss falls, a killed-and-resumed run ends where
// an uninterrupted one does, the run folder holds what it promises, and a bad checkpoint is named.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <utility>

#include "cli_runner.h"
#include "datasets/label_io.h"
#include "error_message.h"
#include "imagenet_checkpoint.h"
#include "ragrasp/core/files.h"
#include "ragrasp/deploy/predictor.h"
#include "ragrasp/deploy/torchscript_export.h"
#include "ragrasp/eval/evaluator.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/grasp_batches.h"
#include "ragrasp/io/run_split.h"
#include "ragrasp/ram/anchor_coder.h"
#include "ragrasp/ram/grasp_loss.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/mixed_precision.h"
#include "ragrasp/train/run_folder.h"
#include "ragrasp/train/train_step.h"
#include "ragrasp/train/trainer.h"
#include "test_support.h"
#include "tiny_training_set.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

TrainSettings quiet_settings(const std::string& out_root, std::ostringstream& log) {
  TrainSettings s;
  s.out_root = out_root;
  s.threads = 2;
  s.workers = 2;
  s.detection_images = 2;
  s.log = &log;
  return s;
}

RunRecord tiny_record() {
  RunRecord r;
  r.data = testing::TinyTrainingSet::get().prepared;
  r.train_limit = 3;  // 6 training images: batches of 4 and 2
  r.test_limit = 1;
  return r;
}

TEST(Trainer, LossFallsOverAFewStepsOnATinyBatch) {
  torch::set_num_threads(2);
  torch::manual_seed(3);
  const Config config = load_config(testing::tiny_config(testing::TinyTrainingSet::get().root + "/steps", 1));
  auto net = build_model(config.model);
  net->train();
  torch::optim::AdamW optimizer(net->parameters(), torch::optim::AdamWOptions(1e-3).betas({0.9, 0.99}));
  BatchOptions options;
  options.batch_size = 4;
  options.shuffle = false;
  GraspBatches batches(load_prepared(testing::TinyTrainingSet::get().prepared).train, options);
  batches.start_epoch(1);
  const Batch batch = *batches.next();
  const AnchorConfig anchors = anchor_config_of(config.model);
  const AnchorTargets targets = encode_targets(batch.labels, anchors);
  std::vector<double> losses;
  for (int step = 0; step < 8; ++step) {
    const LossTerms terms = grasp_loss(net->forward(batch.images), targets, config.train.loss);
    optimizer.zero_grad();
    terms.total.backward();
    optimizer.step();
    losses.push_back(terms.total.item<double>());
  }
  EXPECT_LT(losses.back(), 0.7 * losses.front()) << "losses: " << ::testing::PrintToString(losses);
}

void expect_same_final_weights(const std::string& straight, const std::string& resumed) {
  const Config config = load_config(straight + "/config.yaml");
  auto a = build_model(config.model), b = build_model(config.model);
  const CheckpointMeta ma = load_checkpoint(straight + "/last.ckpt", a, nullptr, config.model.name);
  const CheckpointMeta mb = load_checkpoint(resumed + "/last.ckpt", b, nullptr, config.model.name);
  EXPECT_EQ(ma.epoch, 2);
  EXPECT_EQ(mb.epoch, 2);
  const auto pa = a->named_parameters(), pb = b->named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  double worst = 0;
  for (const auto& p : pa) worst = std::max(worst, (p.value() - pb[p.key()]).abs().max().item<double>());
  const auto ba = a->named_buffers(), bb = b->named_buffers();
  for (const auto& p : ba)
    if (p.value().is_floating_point()) worst = std::max(worst, (p.value() - bb[p.key()]).abs().max().item<double>());
  EXPECT_LE(worst, 1e-6);
  // The second epoch's table row agrees as well (losses and accuracies, not the timings).
  const auto ra = read_epochs_csv(straight + "/epochs.csv"), rb = read_epochs_csv(resumed + "/epochs.csv");
  ASSERT_EQ(ra.size(), 2u);
  ASSERT_EQ(rb.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(ra[i].epoch, rb[i].epoch);
    EXPECT_NEAR(ra[i].loss, rb[i].loss, 1e-5 * std::max(1.0, ra[i].loss));
    EXPECT_EQ(ra[i].mean_acc, rb[i].mean_acc);
    EXPECT_EQ(ra[i].sweeps_acc, rb[i].sweeps_acc);
  }
  EXPECT_EQ(load_config(resumed + "/config.yaml").train.epochs, 2);
}

void expect_complete_run_folder(const fs::path& dir, const std::string& log) {
  EXPECT_EQ(dir.filename().string(), "tiny-ragt-3-1");
  const std::string csv = test::read_file(dir / "epochs.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "epoch,loss,loss_pos,loss_neg,loss_reg,sss_acc,nss_acc,mean_acc,images_per_s,seconds,sweeps_acc");
  const auto rows = read_epochs_csv(dir / "epochs.csv");
  ASSERT_EQ(rows.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(rows[i].epoch, i + 1);
    EXPECT_GT(rows[i].loss, 0);
    EXPECT_GT(rows[i].images_per_s, 0);
    EXPECT_GE(rows[i].mean_acc, 0);
    EXPECT_LE(rows[i].mean_acc, 1);
    // Every threshold of the sweeps is the headline's or stricter.
    EXPECT_GE(rows[i].sweeps_acc, 0);
    EXPECT_LE(rows[i].sweeps_acc, rows[i].mean_acc + 1e-6);
  }
  const cv::Mat curves = cv::imread((dir / "curves.png").string());
  ASSERT_FALSE(curves.empty());
  EXPECT_GT(curves.cols, curves.rows);

  EXPECT_EQ(read_checkpoint_meta(dir / "last.ckpt").epoch, 2);
  const CheckpointMeta best = read_checkpoint_meta(dir / "best.ckpt");
  EXPECT_GE(best.epoch, 1);
  EXPECT_EQ(best.model, "TINY-RAGT/3");

  // The resolved config reads back, with the data set's anchors and the input size used.
  const Config used = load_config(dir / "config.yaml");
  const DatasetInfo info = read_dataset_info(testing::TinyTrainingSet::get().prepared + "/dataset.json");
  EXPECT_EQ(used.model.anchor_w, info.anchor_w);
  EXPECT_EQ(used.model.anchor_h, info.anchor_h);
  EXPECT_EQ(used.model.input_size, square_input(testing::kTinyInput));
  EXPECT_EQ(used.model.head.at("width"), 32);
  EXPECT_EQ(best.anchor_w, info.anchor_w);
  EXPECT_TRUE(fs::is_regular_file(dir / "dataset.json"));
  EXPECT_EQ(read_run_record(dir.string()).train_limit, 3u);

  const std::string md = test::read_file(dir / "results.md");
  for (const char* part :
       {"| Model | SSS (%) | NSS (%) | Mean (%) |", "| TINY-RAGT/3 |", "## Angle sweep", "## IoU sweep"})
    EXPECT_NE(md.find(part), std::string::npos) << part << "\n" << md;
  std::ifstream json_in(dir / "results.json");
  const auto json = nlohmann::json::parse(json_in);
  EXPECT_EQ(json.at("sss").at("images"), 1);
  EXPECT_EQ(json.at("nss").at("images"), 1);
  EXPECT_EQ(json.at("epoch"), best.epoch);
  int drawn = 0;
  for (const auto& entry : fs::directory_iterator(dir / "detections"))
    drawn += !cv::imread(entry.path().string()).empty();
  EXPECT_EQ(drawn, 2);
  EXPECT_NE(log.find("images/s"), std::string::npos) << log;
}

// Two epochs straight, and one epoch then a resume to two: one test, so that the runs are trained once.
TEST(Trainer, ResumedRunEqualsUninterruptedOneAndTheRunFolderIsComplete) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs";
  std::ostringstream log1, log2, log3;
  const std::string straight =
      train_new_run(load_config(testing::tiny_config(root + "/cfg2", 2)), tiny_record(), quiet_settings(root, log1))
          .run_dir;
  const std::string resumed =
      train_new_run(load_config(testing::tiny_config(root + "/cfg1", 1)), tiny_record(), quiet_settings(root, log2))
          .run_dir;
  const TrainResult result = resume_run(resumed, 2, quiet_settings(root, log3));
  EXPECT_EQ(result.epochs, 2);
  EXPECT_NE(log3.str().find("resumed"), std::string::npos) << log3.str();
  expect_same_final_weights(straight, resumed);
  expect_complete_run_folder(straight, log1.str());

  // evaluate --checkpoint scores the run's best.ckpt on the data it recorded, as results.json says.
  const std::string json = root + "/evaluate.json";
  const test::CliRun cli = test::run_ragrasp("evaluate --checkpoint '" + straight + "' --json '" + json + "'");
  ASSERT_EQ(cli.code, 0) << cli.output;
  const auto results = test::read_json_file(straight + "/results.json");
  const auto evaluated = test::read_json_file(json);
  EXPECT_EQ(evaluated.at("images"), 2);
  EXPECT_EQ(evaluated.at("angle_sweep"), results.at("overall").at("angle_sweep"));
  // The headline figure and each subset's, as results.json gives them.
  EXPECT_EQ(evaluated.at("mean").at("angle_sweep"), results.at("mean").at("angle_sweep"));
  EXPECT_EQ(evaluated.at("subsets").at("SSS").at("iou_sweep"), results.at("sss").at("iou_sweep"));
  EXPECT_EQ(evaluated.at("subsets").at("NSS").at("iou_sweep"), results.at("nss").at("iou_sweep"));
  EXPECT_EQ(evaluated.at("flip_average"), false);
  // --flip-average scores the same images with each one's output averaged over its flips, and says so.
  const test::CliRun flipped =
      test::run_ragrasp("evaluate --checkpoint '" + straight + "' --flip-average --json '" + json + "'");
  ASSERT_EQ(flipped.code, 0) << flipped.output;
  EXPECT_NE(flipped.output.find("each averaged with its three flips"), std::string::npos) << flipped.output;
  const auto flip_json = test::read_json_file(json);
  EXPECT_EQ(flip_json.at("images"), 2);
  EXPECT_EQ(flip_json.at("flip_average"), true);
  const test::CliRun refused =
      test::run_ragrasp("evaluate --predictions x.txt --labels . --flip-average --json '" + json + "'");
  EXPECT_NE(refused.code, 0);
  EXPECT_NE(refused.output.find("--flip-average is not for --predictions: it scores stored boxes and runs no model"),
            std::string::npos)
      << refused.output;
}

// Runs of the tiny model under `root` that differ only in length: two epochs, then one (the first's first epoch).
std::pair<std::string, std::string> two_and_one_epoch_runs(const std::string& root) {
  std::ostringstream log;
  const std::string two =
      train_new_run(load_config(testing::tiny_config(root + "/cfg2", 2)), tiny_record(), quiet_settings(root, log))
          .run_dir;
  const std::string one =
      train_new_run(load_config(testing::tiny_config(root + "/cfg1", 1)), tiny_record(), quiet_settings(root, log))
          .run_dir;
  return {two, one};
}

// A second epoch that ties the first on the validation mean takes best.ckpt when it is ahead over the sensitivity
// sweeps, and when it is level there too; behind there, the first keeps it. The first epoch's figures are set, in
// copies of a one-epoch run's epochs.csv, to the second epoch's as an uninterrupted run scores it, and the copies
// are resumed: a resumed epoch scores as the uninterrupted one does.
TEST(Trainer, AValidationTieGoesToTheEpochAheadOverTheSweeps) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-ties";
  const auto [straight, first] = two_and_one_epoch_runs(root);
  const EpochRow second = read_epochs_csv(straight + "/epochs.csv").at(1);
  struct Case {
    double sweeps_shift;  // the first epoch's sweeps_acc against the second's
    int best_epoch;
    std::string note;  // on the second epoch's line
  };
  const std::vector<Case> cases{
      {-0.01, 2, " (best: level with epoch 1, ahead over the sensitivity sweeps)"},
      {0.0, 2, " (best: level with epoch 1 over the sensitivity sweeps too, the later kept)"},
      {0.01, 1, ""},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::string run = root + "/tie-" + std::to_string(i);
    fs::copy(first, run, fs::copy_options::recursive);
    std::vector<EpochRow> rows = read_epochs_csv(run + "/epochs.csv");
    ASSERT_EQ(rows.size(), 1u);
    rows[0].mean_acc = second.mean_acc;
    rows[0].sweeps_acc = second.sweeps_acc + cases[i].sweeps_shift;
    write_file_atomically(run + "/epochs.csv", epochs_csv(rows));
    std::ostringstream resumed;
    resume_run(run, 2, quiet_settings(root, resumed));
    const std::vector<EpochRow> after = read_epochs_csv(run + "/epochs.csv");
    ASSERT_EQ(after.size(), 2u);
    EXPECT_EQ(after[1].mean_acc, second.mean_acc);
    EXPECT_EQ(after[1].sweeps_acc, second.sweeps_acc);
    EXPECT_EQ(read_checkpoint_meta(run + "/best.ckpt").epoch, cases[i].best_epoch) << resumed.str();
    const std::string text = resumed.str();
    const std::size_t line = text.find("epoch 2/2: ");
    ASSERT_NE(line, std::string::npos) << text;
    const std::string epoch_line = text.substr(line, text.find('\n', line) - line);
    if (cases[i].note.empty())
      EXPECT_EQ(epoch_line.find(" (best"), std::string::npos) << epoch_line;
    else
      EXPECT_NE(epoch_line.find(cases[i].note + " |"), std::string::npos) << epoch_line;
  }
}

// A run killed after writing last.ckpt and before best.ckpt holds the best.ckpt of an earlier epoch. Resumed, it
// catches up: the last epoch's weights (last.ckpt's) become best.ckpt when its figures take it, and best.ckpt
// stays where they do not. The kill is played by copying a one-epoch run's best.ckpt into a two-epoch run.
TEST(Trainer, AResumeCatchesUpTheBestCheckpointThatAKillLeftBehind) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-catch-up";
  const auto [straight, first] = two_and_one_epoch_runs(root);
  const Config config = load_config(straight + "/config.yaml");
  const auto weights = [&](const std::string& checkpoint) {
    auto net = build_model(config.model);
    load_checkpoint(checkpoint, net, nullptr, config.model.name);
    std::vector<torch::Tensor> out;
    for (const torch::Tensor& p : net->parameters()) out.push_back(p.detach().clone());
    return out;
  };
  for (const bool second_ahead : {true, false}) {
    const std::string run = root + (second_ahead ? "/ahead" : "/behind");
    fs::copy(straight, run, fs::copy_options::recursive);
    fs::copy_file(first + "/best.ckpt", run + "/best.ckpt", fs::copy_options::overwrite_existing);
    std::vector<EpochRow> rows = read_epochs_csv(run + "/epochs.csv");
    ASSERT_EQ(rows.size(), 2u);
    rows[0].mean_acc = second_ahead ? 0.5 : 0.9;
    rows[1].mean_acc = second_ahead ? 0.9 : 0.5;
    write_file_atomically(run + "/epochs.csv", epochs_csv(rows));
    std::ostringstream resumed;
    resume_run(run, 0, quiet_settings(root, resumed));
    EXPECT_EQ(read_checkpoint_meta(run + "/best.ckpt").epoch, second_ahead ? 2 : 1) << resumed.str();
    EXPECT_EQ(resumed.str().find("epoch 2 took best.ckpt from epoch 1 before the run stopped") != std::string::npos,
              second_ahead)
        << resumed.str();
    const std::vector<torch::Tensor> best = weights(run + "/best.ckpt"),
                                     expected = weights(second_ahead ? run + "/last.ckpt" : first + "/best.ckpt");
    ASSERT_EQ(best.size(), expected.size());
    for (std::size_t i = 0; i < best.size(); ++i) EXPECT_TRUE(torch::equal(best[i], expected[i])) << i;
  }
  // Killed between epoch 1's last.ckpt and its best.ckpt: no best.ckpt yet, and the resume writes it from
  // last.ckpt. Later, a best.ckpt that is missing was moved or deleted, and the resume says so.
  const std::string unwritten = root + "/no-best-yet";
  fs::copy(first, unwritten, fs::copy_options::recursive);
  fs::remove(unwritten + "/best.ckpt");
  std::ostringstream resumed;
  resume_run(unwritten, 0, quiet_settings(root, resumed));
  EXPECT_NE(resumed.str().find("epoch 1 had not written it when the run stopped"), std::string::npos) << resumed.str();
  EXPECT_EQ(read_checkpoint_meta(unwritten + "/best.ckpt").epoch, 1);
  const std::vector<torch::Tensor> best = weights(unwritten + "/best.ckpt"), last = weights(unwritten + "/last.ckpt");
  ASSERT_EQ(best.size(), last.size());
  for (std::size_t i = 0; i < best.size(); ++i) EXPECT_TRUE(torch::equal(best[i], last[i])) << i;
  // best.ckpt keeps no optimiser state: loaded for a resume, it is refused rather than restarting AdamW.
  {
    auto net = build_model(config.model);
    torch::optim::AdamW adamw(net->parameters());
    const std::string e = test::runtime_error_of(
        [&] { load_checkpoint(unwritten + "/best.ckpt", net, &adamw, config.model.name); }, "loaded, no error");
    EXPECT_NE(e.find("holds no optimiser state"), std::string::npos) << e;
  }
  // A set prepared again (other anchors) under the run's data folder is not the set the run started on.
  const std::string reprepared = root + "/reprepared";
  fs::copy(first, reprepared, fs::copy_options::recursive);
  nlohmann::json info = test::read_json_file(reprepared + "/dataset.json");
  info["anchor_w"] = info["anchor_w"].get<double>() + 1;
  write_file_atomically(reprepared + "/dataset.json", info.dump(1));
  std::ostringstream other_set;
  const std::string other =
      test::runtime_error_of([&] { resume_run(reprepared, 2, quiet_settings(root, other_set)); }, "resumed");
  EXPECT_NE(other.find(reprepared + "/dataset.json: the run started on another preparation of"), std::string::npos)
      << other;
  const std::string lost = root + "/best-lost";
  fs::copy(straight, lost, fs::copy_options::recursive);
  fs::remove(lost + "/best.ckpt");
  std::ostringstream refused;
  const std::string gone =
      test::runtime_error_of([&] { resume_run(lost, 0, quiet_settings(root, refused)); }, "resumed");
  EXPECT_NE(gone.find(lost + "/best.ckpt: no such checkpoint, though 2 epochs are done"), std::string::npos) << gone;
}

// A model that predicts with flip averaging (model.flip_average) is scored so at the end of its run, with
// best.ckpt's one pass beside; evaluate, detect and export follow its config unless a flag says otherwise.
TEST(Trainer, AFlipAveragedModelIsScoredAndUsedAsItPredicts) {
  const testing::TinyTrainingSet& tiny = testing::TinyTrainingSet::get();
  const std::string root = tiny.root + "/runs-flips";
  std::ostringstream log;
  const std::string config = testing::tiny_config(root, 1, "  flip_average: true\n");
  const std::string run = train_new_run(load_config(config), tiny_record(), quiet_settings(root, log)).run_dir;
  EXPECT_NE(log.str().find("\n  test scores: each image averaged with its three flips (model.flip_average), best.ckpt "
                           "in one pass beside; validation runs one pass\n"),
            std::string::npos)
      << log.str();
  EXPECT_NE(log.str().find("test (2 images, each averaged with its three flips)"), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("; best.ckpt in one pass mean"), std::string::npos) << log.str();
  const auto results = test::read_json_file(run + "/results.json");
  EXPECT_EQ(results.at("flip_average"), true);
  EXPECT_EQ(results.at("single_pass").at("overall").at("images"), 2);
  const std::string md = test::read_file(fs::path(run) / "results.md");
  for (const char* part : {"| TINY-RAGT/3, best.ckpt in one pass |", "Each image averaged with its three flips"})
    EXPECT_NE(md.find(part), std::string::npos) << part << "\n" << md;

  // The run's one-pass figure is the unflipped view of its four passes: the boxes of a pass of its own, and
  // the flip-averaged boxes those of best_detections with flips, to the bit.
  const Config used = load_config(config);
  auto net = build_model(used.model);
  load_checkpoint(run + "/best.ckpt", net, nullptr, used.model.name);
  const PreparedDataset set = load_prepared(tiny.prepared);
  std::vector<PreparedSample> samples = set.train;
  samples.insert(samples.end(), set.test.begin(), set.test.end());
  const AnchorConfig anchors = anchors_of_weights(used.model, run + "/best.ckpt");
  EvalOptions options;
  options.flip_average = false;
  const std::vector<Detection> one_pass = best_detections(net, samples, anchors, options);
  options.flip_average = true;
  const std::vector<Detection> averaged = best_detections(net, samples, anchors, options);
  const FlipAveragedDetections views = flip_averaged_detections(net, samples, anchors, options);
  ASSERT_EQ(views.single_pass.size(), samples.size());
  ASSERT_EQ(views.averaged.size(), samples.size());
  int differ = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(views.averaged[i].row, averaged[i].row) << i;
    EXPECT_EQ(views.averaged[i].confidence, averaged[i].confidence) << i;
    EXPECT_EQ(views.single_pass[i].row, one_pass[i].row) << i;
    EXPECT_NEAR(views.single_pass[i].confidence, one_pass[i].confidence, 1e-5) << i;
    EXPECT_NEAR(views.single_pass[i].grasp.cx, one_pass[i].grasp.cx, 1e-3) << i;
    EXPECT_NEAR(views.single_pass[i].grasp.theta, one_pass[i].grasp.theta, 1e-3) << i;
    differ += views.single_pass[i].row != views.averaged[i].row ||
              std::abs(views.single_pass[i].confidence - views.averaged[i].confidence) > 1e-4;
  }
  EXPECT_GT(differ, 0);  // the two are different predictions

  // evaluate scores as the config says, and in one pass when told: the run's two figures.
  const std::string json = root + "/evaluate.json";
  const test::CliRun flipped = test::run_ragrasp("evaluate --checkpoint '" + run + "' --json '" + json + "'");
  ASSERT_EQ(flipped.code, 0) << flipped.output;
  EXPECT_NE(flipped.output.find("each image averaged with its three flips; fp32"), std::string::npos) << flipped.output;
  EXPECT_EQ(test::read_json_file(json).at("flip_average"), true);
  EXPECT_EQ(test::read_json_file(json).at("angle_sweep"), results.at("overall").at("angle_sweep"));
  const test::CliRun single =
      test::run_ragrasp("evaluate --checkpoint '" + run + "' --no-flip-average --json '" + json + "'");
  ASSERT_EQ(single.code, 0) << single.output;
  EXPECT_EQ(test::read_json_file(json).at("flip_average"), false);
  EXPECT_EQ(test::read_json_file(json).at("angle_sweep"), results.at("single_pass").at("overall").at("angle_sweep"));
  const test::CliRun both =
      test::run_ragrasp("evaluate --checkpoint '" + run + "' --flip-average --no-flip-average --json '" + json + "'");
  EXPECT_NE(both.code, 0) << both.output;

  // detect and export say how they predict.
  const std::string scene = tiny.root + "/raw/img/single-complex/000007r.png";
  const std::string detect = "detect --config '" + run + "/config.yaml' --weights '" + run + "/best.ckpt' --image '" +
                             scene + "' --out '" + root + "/grasps.png'";
  const test::CliRun detected = test::run_ragrasp(detect);
  ASSERT_EQ(detected.code, 0) << detected.output;
  EXPECT_NE(detected.output.find("averaged with its three flips"), std::string::npos) << detected.output;
  const test::CliRun detected_once = test::run_ragrasp(detect + " --no-flip-average");
  ASSERT_EQ(detected_once.code, 0) << detected_once.output;
  EXPECT_EQ(detected_once.output.find("averaged with its three flips"), std::string::npos) << detected_once.output;
  const test::CliRun exported = test::run_ragrasp("export '" + run + "/config.yaml' --weights '" + run +
                                                  "/best.ckpt' --out '" + root + "/net.pt' --decode");
  ASSERT_EQ(exported.code, 0) << exported.output;
  EXPECT_NE(exported.output.find("each image averaged with its three flips"), std::string::npos) << exported.output;
  ArchiveInfo info;
  load_archive(root + "/net.pt", &info);
  EXPECT_TRUE(info.flip_average);
  EXPECT_TRUE(info.decoded);
}

// With a weight average and bf16 autocast: the checkpoints hold the average as their weights and the raw
// weights beside them, and a resumed run still ends where an uninterrupted one does.
TEST(Trainer, AveragedBf16RunResumesExactly) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-averaged";
  auto config_for = [&](const std::string& dir, int epochs) {
    const std::string path = testing::tiny_config(root + "/" + dir, epochs);
    std::ofstream(path, std::ios::app) << "  ema_decay: 0.9\n  precision: bf16\n";
    return load_config(path);
  };
  std::ostringstream log1, log2, log3;
  const std::string straight = train_new_run(config_for("cfg2", 2), tiny_record(), quiet_settings(root, log1)).run_dir;
  const std::string resumed = train_new_run(config_for("cfg1", 1), tiny_record(), quiet_settings(root, log2)).run_dir;
  resume_run(resumed, 2, quiet_settings(root, log3));
  expect_same_final_weights(straight, resumed);
  const Config used = load_config(straight + "/config.yaml");
  EXPECT_EQ(used.train.ema_decay, 0.9);
  // The precision the run trained in: bf16 where this CPU has bf16 instructions; else fp32, and the run says
  // why in its log, run.json and results.md.
  const std::string fallback = read_run_record(straight).precision_fallback;
  if (cpu_has_fast_bf16()) {
    EXPECT_EQ(used.train.precision, Precision::kBFloat16);
    EXPECT_EQ(fallback, "");
  } else {
    EXPECT_EQ(used.train.precision, Precision::kFloat32);
    EXPECT_NE(fallback.find(why_bf16_is_slow()), std::string::npos) << fallback;
    EXPECT_NE(log1.str().find("train.precision: " + fallback), std::string::npos) << log1.str();
    EXPECT_NE(test::read_file(straight + "/results.md").find("Note: train.precision: " + fallback), std::string::npos);
  }

  auto average = build_model(used.model), raw = build_model(used.model), again = build_model(used.model);
  load_checkpoint(straight + "/last.ckpt", average, nullptr, used.model.name, &raw);
  load_checkpoint(resumed + "/last.ckpt", again, nullptr, used.model.name, &again);  // its raw weights
  double average_to_raw = 0, raw_to_raw = 0;
  const auto pa = average->named_parameters(), pr = raw->named_parameters(), pg = again->named_parameters();
  for (const auto& p : pr) {
    average_to_raw = std::max(average_to_raw, (pa[p.key()] - p.value()).abs().max().item<double>());
    raw_to_raw = std::max(raw_to_raw, (pg[p.key()] - p.value()).abs().max().item<double>());
  }
  EXPECT_GT(average_to_raw, 1e-4);  // an average, not a copy
  EXPECT_LE(raw_to_raw, 1e-6);
  // best.ckpt is for use: the average alone, and asking it for raw weights is an error that names it.
  auto unused = build_model(used.model);
  try {
    load_checkpoint(straight + "/best.ckpt", average, nullptr, used.model.name, &unused);
    FAIL() << "best.ckpt has no raw weights";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("best.ckpt: no 'training_weights'"), std::string::npos) << e.what();
  }
}

// evaluate --raw-weights: a run folder means its last.ckpt, whose raw weights are scored instead of their
// average, with the boxes the raw weights predict; best.ckpt, which keeps only the average, is refused by name.
TEST(Trainer, EvaluateScoresTheRawWeightsBesideTheAverage) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-raw-weights";
  const std::string config_path = testing::tiny_config(root + "/cfg", 1);
  std::ofstream(config_path, std::ios::app) << "  ema_decay: 0.9\n";
  const Config config = load_config(config_path);
  std::ostringstream log;
  const std::string run = train_new_run(config, tiny_record(), quiet_settings(root, log)).run_dir;
  const std::string data = testing::TinyTrainingSet::get().prepared;

  EvalOptions options;  // the eager path in one pass, as best_detections runs a GraspNet: the same arithmetic
  options.inference.path = InferencePath::kEager;
  options.flip_average = false;
  EvalOptions raw_options = options;
  raw_options.raw_weights = true;
  const CheckpointEvaluation raw = evaluate_checkpoint(run, data, raw_options);
  EXPECT_EQ(raw.checkpoint, run + "/last.ckpt");
  EXPECT_TRUE(raw.raw_weights);
  auto average_net = build_model(config.model), raw_net = build_model(config.model);
  load_checkpoint(run + "/last.ckpt", average_net, nullptr, config.model.name, &raw_net);
  const PreparedDataset set = load_prepared(data);
  const AnchorConfig anchors = anchors_of_weights(config.model, run + "/last.ckpt");
  const std::vector<Detection> want = best_detections(raw_net, set.test, anchors, options);
  const CheckpointEvaluation average = evaluate_checkpoint(run + "/last.ckpt", data, options);
  EXPECT_FALSE(average.raw_weights);
  ASSERT_EQ(raw.best.size(), want.size());
  ASSERT_EQ(average.best.size(), want.size());
  double raw_to_average = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(raw.best[i].row, want[i].row) << i;
    EXPECT_NEAR(raw.best[i].confidence, want[i].confidence, 1e-6) << i;
    raw_to_average = std::max(raw_to_average, std::abs(raw.best[i].confidence - average.best[i].confidence));
  }
  EXPECT_GT(raw_to_average, 1e-3);  // the average was not what the flag scored

  const test::CliRun cli =
      test::run_ragrasp("evaluate --checkpoint " + run + " --raw-weights --json " + root + "/raw.json");
  ASSERT_EQ(cli.code, 0) << cli.output;
  EXPECT_NE(cli.output.find("last.ckpt (TINY-RAGT/3, epoch 1, its raw weights, not their moving average)"),
            std::string::npos)
      << cli.output;
  EXPECT_TRUE(test::read_json_file(root + "/raw.json")["raw_weights"].get<bool>());
  const test::CliRun refused =
      test::run_ragrasp("evaluate --checkpoint " + run + "/best.ckpt --raw-weights --json " + root + "/no.json");
  EXPECT_NE(refused.code, 0);
  EXPECT_NE(refused.output.find("best.ckpt: no 'training_weights' in the checkpoint: only a run's last.ckpt keeps"),
            std::string::npos)
      << refused.output;
  EXPECT_FALSE(fs::exists(root + "/no.json"));
}

// train.fp32_epochs: the epochs it counts train in fp32 whatever train.precision says, the later ones in that.
TEST(Trainer, Fp32EpochsComeBeforeTheConfiguredPrecision) {
  const bool bf16 = cpu_has_fast_bf16();  // without bf16 instructions every epoch trains in fp32
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-fp32-epochs";
  auto train = [&](const std::string& dir, const std::string& precision) {
    const std::string path = testing::tiny_config(root + "/" + dir, 2);
    std::ofstream(path, std::ios::app) << precision;
    std::ostringstream log;
    return train_new_run(load_config(path), tiny_record(), quiet_settings(root, log)).run_dir;
  };
  const std::string fp32 = train("fp32", "");
  const std::string first = train("first", "  precision: bf16\n  fp32_epochs: 1\n");
  const std::string both = train("both", "  precision: bf16\n  fp32_epochs: 2\n");
  const auto a = read_epochs_csv(fp32 + "/epochs.csv"), f = read_epochs_csv(first + "/epochs.csv"),
             b = read_epochs_csv(both + "/epochs.csv");
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(f.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(f[0].loss, a[0].loss);  // epoch 1 in fp32
  if (bf16)
    EXPECT_NE(f[1].loss, a[1].loss);  // epoch 2 in bf16
  else
    EXPECT_EQ(f[1].loss, a[1].loss);  // epoch 2 in fp32 too
  EXPECT_EQ(b[1].loss, a[1].loss);
  expect_same_final_weights(fp32, both);
  EXPECT_EQ(load_config(first + "/config.yaml").train.fp32_epochs, 1);
  EXPECT_EQ(load_config(first + "/config.yaml").train.precision, bf16 ? Precision::kBFloat16 : Precision::kFloat32);
  EXPECT_EQ(read_run_record(first).precision_fallback.empty(), bf16);
}

// train.progressive: an epoch at the smaller size takes the step that a model of that size (its anchors scaled
// alike) takes on the batch resized to it; the later epochs train at the model's size.
TEST(TrainStep, ProgressiveEpochsTrainAsTheModelAtTheSmallerSizeWould) {
  torch::set_num_threads(2);
  // The tiny model at 128 px, its first epoch at 64; and the same model at 64 px.
  Config big =
      load_config(testing::tiny_config(testing::TinyTrainingSet::get().root + "/progressive", 2, "  dropout: 0.0\n"));
  big.model.input_size = square_input(128), big.train.progressive = {square_input(64), 1};
  Config small = big;
  small.model.input_size = square_input(64), small.model.anchor_w /= 2, small.model.anchor_h /= 2;
  small.train.progressive.epochs = 0;
  BatchOptions options;
  options.batch_size = 4, options.shuffle = false;
  GraspBatches batches(load_prepared(testing::TinyTrainingSet::get().prepared).train, options);
  batches.start_epoch(1);
  const Batch at_128 = resized(*batches.next(), square_input(128)), at_64 = resized(at_128, square_input(64));
  torch::manual_seed(3);
  models::GraspNet a = build_model(big.model), b = build_model(small.model);
  {
    // The same weights; each keeps the stored position code of its own grid (the code the other computes there).
    torch::NoGradGuard no_grad;
    const auto weights = a->named_parameters(), buffers = a->named_buffers();
    for (auto& p : b->named_parameters()) p.value().copy_(weights[p.key()]);
    for (auto& x : b->named_buffers())
      if (x.key().find("position_encoding") == std::string::npos) x.value().copy_(buffers[x.key()]);
  }
  a->train(), b->train();
  TrainStep progressive(big, a, nullptr, torch::kCPU, 2), smaller(small, b, nullptr, torch::kCPU, 2);
  EXPECT_EQ(progressive.input_size(1), square_input(64));
  EXPECT_EQ(progressive.input_size(2), square_input(128));
  EXPECT_EQ(smaller.input_size(1), square_input(64));
  const StepLosses p = progressive.run(at_128, 1, 0), s = smaller.run(at_64, 1, 0);
  EXPECT_NEAR(p.total, s.total, 1e-6 * s.total);
  EXPECT_NEAR(p.pos, s.pos, 1e-6 * s.pos);
  EXPECT_NEAR(p.neg, s.neg, 1e-6 * s.neg);
  EXPECT_NEAR(p.reg, s.reg, 1e-6 * s.reg);
  const auto pa = a->parameters(), pb = b->parameters();
  ASSERT_EQ(pa.size(), pb.size());
  double worst = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) worst = std::max(worst, (pa[i] - pb[i]).abs().max().item<double>());
  EXPECT_LT(worst, 1e-6);
  // Epoch 2 at 128 px: a 4x4 grid of targets for the net's 4x4 output (a mismatch would throw).
  EXPECT_TRUE(std::isfinite(progressive.run(at_128, 2, 1).total));
}

// model.init and train.assignment reach the training: each changes the loss of the first epoch (the tiny
// scenes put several grasps on one anchor), and the run's config.yaml records it.
TEST(Trainer, InitAndAssignmentOptionsReachTheTraining) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-options";
  auto train = [&](const std::string& dir, const std::string& model_keys, const std::string& train_keys) {
    const std::string path = testing::tiny_config(root + "/" + dir, 1, model_keys);
    std::ofstream(path, std::ios::app) << train_keys;
    std::ostringstream log;
    return train_new_run(load_config(path), tiny_record(), quiet_settings(root, log)).run_dir;
  };
  const std::string plain = train("plain", "", "");
  const std::string central = train("central", "", "  assignment: central\n");
  const std::string zeroed = train("zeroed", "  init: zero_residual\n", "");
  const auto p = read_epochs_csv(plain + "/epochs.csv"), c = read_epochs_csv(central + "/epochs.csv"),
             z = read_epochs_csv(zeroed + "/epochs.csv");
  ASSERT_EQ(p.size(), 1u);
  ASSERT_EQ(c.size(), 1u);
  ASSERT_EQ(z.size(), 1u);
  EXPECT_NE(c[0].loss_reg, p[0].loss_reg);
  EXPECT_NE(z[0].loss, p[0].loss);
  EXPECT_EQ(load_config(central + "/config.yaml").train.assignment, LabelAssignment::kCentral);
  EXPECT_EQ(load_config(zeroed + "/config.yaml").model.init, Initialisation::kZeroResidual);
  EXPECT_EQ(load_config(plain + "/config.yaml").train.assignment, LabelAssignment::kLast);
}

// Which images choose best.ckpt: the prepared validation lists by default, a share carved from a set prepared
// before validation lists (and said so), an explicit share of the non-test images, or (a run from before) the
// test images.
TEST(RunSplit, BestCheckpointIsChosenOnValidationNeverOnTheTestImages) {
  const PreparedDataset set = load_prepared(testing::TinyTrainingSet::get().prepared);
  ASSERT_EQ(set.validation.size(), 2u);  // one per subset
  RunRecord record;
  record.data = set.root;
  const auto names = [](const std::vector<PreparedSample>& samples) {
    std::set<std::string> out;
    for (const PreparedSample& s : samples) out.insert(s.subset + "/" + s.stem);
    return out;
  };
  const auto expect_disjoint = [&](const RunSplit& split) {
    const auto train = names(split.train), validation = names(split.validation), test = names(split.test);
    for (const auto& v : validation) EXPECT_TRUE(!train.count(v) && !test.count(v)) << v;
    for (const auto& t : train) EXPECT_FALSE(test.count(t)) << t;
  };
  const RunSplit prepared = split_for_run(set, record);
  EXPECT_EQ(names(prepared.validation), names(set.validation));
  EXPECT_EQ(prepared.train.size(), set.train.size());
  EXPECT_FALSE(prepared.validation_is_test);
  EXPECT_NE(prepared.selection.find("validation images of the prepared split"), std::string::npos)
      << prepared.selection;
  expect_disjoint(prepared);

  // The same set with a two-way split.json (validation folded back into train).
  PreparedDataset old = set;
  old.train.insert(old.train.end(), old.validation.begin(), old.validation.end());
  old.validation.clear();
  old.split.validation_share = 0;
  const RunSplit carved = split_for_run(old, record);
  EXPECT_EQ(carved.validation.size(), 1u);  // 5 % of 10, at least one
  EXPECT_EQ(carved.train.size(), 9u);
  EXPECT_NE(carved.selection.find("older two-way split"), std::string::npos) << carved.selection;
  expect_disjoint(carved);

  record.validation_share = 0.3;
  const RunSplit share = split_for_run(set, record);
  EXPECT_EQ(share.train.size() + share.validation.size(), set.train.size() + set.validation.size());
  EXPECT_EQ(share.validation.size(), 3u);
  EXPECT_NE(share.selection.find("30 % share"), std::string::npos) << share.selection;
  expect_disjoint(share);

  record.validation_share = 0;
  const RunSplit test_chosen = split_for_run(set, record);
  EXPECT_TRUE(test_chosen.validation_is_test);
  EXPECT_NE(test_chosen.selection.find("optimistic"), std::string::npos);
}

// The run header and results say how the weights started, what an epoch holds, AdamW's settings and what
// chose best.ckpt; the test images are scored once, at the end.
TEST(Trainer, HeaderAndResultsSayHowTheRunStartedAndWhatChoseItsCheckpoint) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-header";
  const std::string path = testing::tiny_config(root, 1);
  std::string yaml = test::read_file(path);
  yaml.replace(yaml.find("epoch_views: one"), 16, "epoch_views: all");
  std::ofstream(path) << yaml;
  std::ostringstream log;
  const TrainResult result = train_new_run(load_config(path), tiny_record(), quiet_settings(root, log));
  const std::string text = log.str();
  for (const char* part :
       {"weights: from scratch (model.init authors), no ImageNet backbone",
        "epoch: 48 images (6 training images x 8 views: as stored and each of the authors' 7 transforms)",
        "AdamW beta (0.9, 0.999), weight decay 0.01",
        "best.ckpt is chosen on the validation images of the prepared split (2, a 5 % share)", "| validation NSS",
        "test (2 images): best.ckpt (epoch 1, chosen on validation)"})
    EXPECT_NE(text.find(part), std::string::npos) << part << "\n" << text;
  const auto json = test::read_json_file(result.run_dir + "/results.json");
  EXPECT_EQ(json.at("weights_start"), "from scratch (model.init authors), no ImageNet backbone");
  EXPECT_EQ(json.at("training").at("epoch_images"), 48);
  EXPECT_EQ(json.at("training").at("validation_images"), 2);
  EXPECT_NE(json.at("selection").get<std::string>().find("never the test images"), std::string::npos);
  const std::string md = test::read_file(result.run_dir + "/results.md");
  EXPECT_NE(md.find("Weights: from scratch"), std::string::npos) << md;
}

// A 4:3 input as a user runs it: prepare at 128x96 (the 640 x 480 scenes without padding), train, evaluate,
// export and detect; every step takes the shape from the config or the prepared set.
TEST(Trainer, ANonSquareInputRunsFromPrepareToDetection) {
  const testing::TinyTrainingSet& tiny = testing::TinyTrainingSet::get();
  const std::string root = tiny.root + "/runs-128x96", prepared = root + "/prepared";
  const std::string config = testing::tiny_config(root, 1);
  std::string yaml = test::read_file(config);
  yaml.replace(yaml.find("input_size: 64"), 14, "input_size: [128, 96]");
  std::ofstream(config) << yaml << "  transforms: [rot180, hflip]\n";  // no quarter turn: each view at full size

  const test::CliRun prepare =
      test::run_ragrasp("prepare '" + tiny.root + "/raw' '" + prepared + "' --input-size 128x96 --test-per-subset 2");
  ASSERT_EQ(prepare.code, 0) << prepare.output;
  EXPECT_EQ(test::read_json_file(prepared + "/dataset.json").at("input_size"), nlohmann::json::array({128, 96}));
  const cv::Mat image = cv::imread(prepared + "/images/single-simple/000000r.png");
  EXPECT_EQ(image.size(), cv::Size(128, 96));

  const test::CliRun train =
      test::run_ragrasp("train '" + config + "' --data '" + prepared + "' --out '" + root + "/runs' --threads 2");
  ASSERT_EQ(train.code, 0) << train.output;
  EXPECT_NE(train.output.find("at 128x96 px"), std::string::npos) << train.output;
  EXPECT_NE(train.output.find("one view each drawn online: as stored or one of rot180, hflip (train.transforms)"),
            std::string::npos)
      << train.output;
  ASSERT_TRUE(fs::is_directory(root + "/runs")) << train.output;
  const std::string run = fs::directory_iterator(root + "/runs")->path().string();  // the one run folder
  ASSERT_TRUE(fs::is_regular_file(run + "/best.ckpt")) << train.output;
  EXPECT_EQ(test::read_json_file(run + "/results.json").at("training").at("input_size"),
            nlohmann::json::array({128, 96}));
  EXPECT_EQ(read_checkpoint_meta(run + "/best.ckpt").input_size, (ImageSize{128, 96}));

  const test::CliRun evaluate = test::run_ragrasp("evaluate --checkpoint '" + run + "/best.ckpt' --data '" + prepared +
                                                  "' --json '" + root + "/eval.json'");
  ASSERT_EQ(evaluate.code, 0) << evaluate.output;
  // At 64 px the same checkpoint is refused, naming both sizes.
  const test::CliRun other = test::run_ragrasp("evaluate --checkpoint '" + run + "/best.ckpt' --data '" +
                                               tiny.prepared + "' --json '" + root + "/other.json'");
  EXPECT_NE(other.code, 0);
  EXPECT_NE(other.output.find("prepared at 64 px, but"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("takes 128x96 px"), std::string::npos) << other.output;

  const test::CliRun exported = test::run_ragrasp("export '" + config + "' --weights '" + run + "/best.ckpt' --out '" +
                                                  root + "/net.pt' --decode");
  ASSERT_EQ(exported.code, 0) << exported.output;
  EXPECT_NE(exported.output.find("forward(images [N, 3, 96, 128])"), std::string::npos) << exported.output;
  const std::string scene = tiny.root + "/raw/img/single-complex/000007r.png";
  const test::CliRun detect =
      test::run_ragrasp("detect --config '" + config + "' --weights '" + run + "/best.ckpt' --image '" + scene +
                        "' --min-confidence 0 --json '" + root + "/grasps.json' --out '" + root + "/grasps.png'");
  ASSERT_EQ(detect.code, 0) << detect.output;
  const auto grasps = test::read_json_file(root + "/grasps.json").at("detections");
  ASSERT_FALSE(grasps.empty()) << detect.output;
  for (const auto& g : grasps) {  // in the scene's own 640 x 480 pixels
    EXPECT_GE(g.at("cx").get<double>(), 0);
    EXPECT_LE(g.at("cx").get<double>(), 640);
    EXPECT_LE(g.at("cy").get<double>(), 480);
  }
}

// train --pretrained: the backbone starts from the ImageNet file, and the run header, run.json and results.md
// say so.
TEST(Trainer, PretrainedBackboneIsLoadedAndSaidSo) {
  const std::string root = testing::TinyTrainingSet::get().root + "/runs-pretrained";
  const std::string config = testing::tiny_config(root, 1);
  auto net = build_model(load_config(config).model);
  const std::string weights = root + "/mobilevit_s.pt";
  testing::write_imagenet_checkpoint(net, weights);
  const test::CliRun cli = test::run_ragrasp(
      "train '" + config + "' --data '" + testing::TinyTrainingSet::get().prepared + "' --pretrained '" + weights +
      "' --train-limit 2 --test-limit 1 --out '" + root + "/runs' --detections 0 --threads 2");
  ASSERT_EQ(cli.code, 0) << cli.output;
  const std::string start = "the backbone from ImageNet (" + weights + "), the head from scratch (model.init authors)";
  EXPECT_NE(cli.output.find("weights: " + start), std::string::npos) << cli.output;
  const std::string run = root + "/runs/tiny-ragt-3-1";
  EXPECT_EQ(read_run_record(run).weights_start, start);
  EXPECT_NE(test::read_file(run + "/results.md").find("Weights: " + start), std::string::npos);
  EXPECT_EQ(load_config(run + "/config.yaml").model.pretrained, weights);
  // Once the run has started the backbone's file is not needed: evaluating and resuming the run do without it.
  fs::rename(weights, weights + ".gone");
  const test::CliRun evaluated = test::run_ragrasp("evaluate --checkpoint '" + run + "' --json '" + root + "/e.json'");
  EXPECT_EQ(evaluated.code, 0) << evaluated.output;
  std::ostringstream resumed;
  EXPECT_EQ(resume_run(run, 0, quiet_settings(root, resumed)).epochs, 1) << resumed.str();
  fs::rename(weights + ".gone", weights);
  const test::CliRun missing =
      test::run_ragrasp("train '" + config + "' --pretrained '" + root + "/nothing.pt' --out '" + root + "/runs'");
  EXPECT_NE(missing.code, 0);
  EXPECT_NE(missing.output.find("nothing.pt"), std::string::npos) << missing.output;
}

TEST(Trainer, ResumeFromACorruptCheckpointNamesTheFile) {
  // A run folder as train_new_run leaves it, with a checkpoint cut short (a disk that filled up).
  const fs::path dir = fs::path(testing::TinyTrainingSet::get().root) / "corrupt-run";
  fs::remove_all(dir);
  const Config config = load_config(testing::tiny_config(dir.string(), 1));
  write_file_atomically((dir / "config.yaml").string(), config_to_yaml(config));
  write_run_record(dir.string(), tiny_record());
  write_file_atomically((dir / "epochs.csv").string(), epochs_csv({EpochRow{1}}));
  std::ofstream(dir / "last.ckpt", std::ios::binary) << "PK\x03\x04 not the rest of a zip archive";
  std::ostringstream log;
  try {
    resume_run(dir.string(), 2, quiet_settings(dir.parent_path().string(), log));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "last.ckpt").string()), std::string::npos) << e.what();
  }
  // The command line says the same, and fails; so it does when the checkpoint is missing.
  const test::CliRun cli = test::run_ragrasp("train --resume '" + dir.string() + "' --epochs 2 --threads 2");
  EXPECT_EQ(cli.code, 1) << cli.output;
  EXPECT_NE(cli.output.find((dir / "last.ckpt").string()), std::string::npos) << cli.output;
  fs::remove(dir / "last.ckpt");
  const test::CliRun missing = test::run_ragrasp("train --resume '" + dir.string() + "'");
  EXPECT_EQ(missing.code, 1) << missing.output;
  EXPECT_NE(missing.output.find((dir / "last.ckpt").string()), std::string::npos) << missing.output;
}

// Weighted grasp labels train on the synthetic scenes (which carry centre offsets), are recorded in the
// run's config, and are refused, naming a label file, on a set whose labels have no offsets.
TEST(Trainer, WeightedLabelsNeedCentreOffsets) {
  const fs::path root = fs::path(testing::TinyTrainingSet::get().root) / "weighted";
  fs::remove_all(root);
  const std::string path = testing::tiny_config(root.string(), 1);
  std::ofstream(path, std::ios::app) << "  label_weights:\n    enabled: true\n    outer_weight: 0.6\n";
  std::ostringstream log;
  const TrainResult result = train_new_run(load_config(path), tiny_record(), quiet_settings(root.string(), log));
  EXPECT_EQ(result.epochs, 1);
  EXPECT_TRUE(load_config(result.run_dir + "/config.yaml").train.label_weights.enabled);
  // The weights reach the loss: the same run without them (same seed, data and batches) has other losses.
  const std::string unweighted_path = testing::tiny_config((root / "unweighted").string(), 1);
  std::ostringstream unweighted_log;
  const TrainResult unweighted = train_new_run(load_config(unweighted_path), tiny_record(),
                                               quiet_settings((root / "unweighted-runs").string(), unweighted_log));
  const auto weighted_epochs = read_epochs_csv(result.run_dir + "/epochs.csv");
  const auto unweighted_epochs = read_epochs_csv(unweighted.run_dir + "/epochs.csv");
  ASSERT_EQ(weighted_epochs.size(), 1u);
  ASSERT_EQ(unweighted_epochs.size(), 1u);
  EXPECT_NE(std::make_pair(weighted_epochs[0].loss_pos, weighted_epochs[0].loss_reg),
            std::make_pair(unweighted_epochs[0].loss_pos, unweighted_epochs[0].loss_reg));

  // The same set with plain five-column labels.
  const fs::path plain = root / "plain-set";
  fs::copy(testing::TinyTrainingSet::get().prepared, plain, fs::copy_options::recursive);
  for (const auto& entry : fs::recursive_directory_iterator(plain / "labels"))
    if (entry.is_regular_file()) write_txt_labels(entry.path().string(), read_txt_labels(entry.path().string()));
  RunRecord record = tiny_record();
  record.data = plain.string();
  try {
    train_new_run(load_config(path), record, quiet_settings(root.string(), log));
    FAIL() << "weighted labels without centre offsets accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find((plain / "labels").string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("centre offset"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ragrasp
