// The catalogue of bad input: every way of misusing a verb that ragrasp must refuse clearly, as a table. Each
// row builds its bad input in a folder of its own, runs the CLI as a user would, and checks the exit code, the
// words the message must contain, that no C++ stack trace or abort escapes, that the files the row names are
// unchanged on disk, and that no temporary file is left behind. A full disk is a file-size limit (ulimit -f),
// which needs no root.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.h"
#include "ragrasp/core/config.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/ram/registry.h"
#include "test_support.h"
#include "tiny_training_set.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::CliRun;

// The CLI's exit codes: 1 for a refused input, CLI11's for a flag it refuses itself.
constexpr int kRefused = 1, kBadFlag = 105, kNeedsAnotherFlag = 107;

// What every row may use: a small model, its checkpoint, an image, labels and their predictions.
struct Workspace {
  std::string dir;
  std::string config;       // TINY-RAGT/3 at 64 px (tiny_training_set.h)
  std::string weights;      // a ragrasp checkpoint of it
  std::string image;        // a 640x480 synthetic scene
  std::string labels;       // three TXT label files at 416 px
  std::string predictions;  // one row for each of them

  static const Workspace& get() {
    static const Workspace w;
    return w;
  }

 private:
  Workspace() {
    dir = test::fresh_temp_dir("catalogue", "workspace");
    config = testing::tiny_config(dir, 1);
    const Config c = load_config(config);
    models::GraspNet net = build_model(c.model);
    weights = dir + "/tiny.ckpt";
    save_checkpoint(weights, net, nullptr, checkpoint_meta_of(c));
    for (const auto& entry : fs::directory_iterator(testing::TinyTrainingSet::get().root + "/raw/img/single-simple"))
      if (image.empty() || entry.path().string() < image) image = entry.path().string();
    labels = dir + "/labels";
    fs::create_directories(labels);
    std::string csv = "image,cx,cy,w,h,theta_deg\n";
    for (const char* stem : {"a", "b", "c"}) {
      std::ofstream(labels + "/" + stem + ".txt") << "100 100 60 20 0\n";
      csv += std::string(stem) + ",100,100,60,20,0\n";
    }
    predictions = dir + "/predictions.csv";
    std::ofstream(predictions) << csv;
  }
};

std::string write(const std::string& path, const std::string& content) {
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

// A PNG that announces `width` x `height` pixels in its header and holds none.
std::string png_header_only(const std::string& path, uint32_t width, uint32_t height) {
  const auto crc32 = [](const std::string& bytes) {
    uint32_t c = 0xFFFFFFFFu;
    for (unsigned char b : bytes) {
      c ^= b;
      for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
  };
  const auto be32 = [](uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  const auto chunk = [&](const std::string& type, const std::string& data) {
    return be32(static_cast<uint32_t>(data.size())) + type + data + be32(crc32(type + data));
  };
  const std::string ihdr = be32(width) + be32(height) + std::string("\x08\x02\x00\x00\x00", 5);
  return write(path, std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IEND", ""));
}

// One invocation: the arguments, and the files that must be the same after it as before.
struct Invocation {
  std::string args;
  std::vector<std::string> unchanged;
};

struct BadInput {
  std::string kind;  // the class of the problem
  std::string name;  // what the row does, as a test name
  std::function<Invocation(const Workspace&, const std::string& dir)> build;
  int code;
  std::vector<std::string> words;                                        // each must be in the output
  std::string shell;                                                     // before the command, e.g. a file-size limit
  std::function<void(const std::string& dir, const CliRun& run)> after;  // more checks, when given
};

// How a row is named when a test of it fails.
void PrintTo(const BadInput& c, std::ostream* os) { *os << c.kind << " " << c.name; }

std::string detect(const Workspace& w, const std::string& more) {
  return "detect --config " + w.config + " --weights " + w.weights + " " + more;
}

std::string evaluate(const std::string& predictions, const std::string& labels, const std::string& json) {
  return "evaluate --predictions " + predictions + " --labels " + labels + " --json " + json;
}

// Every grasp of `json` (detect --json, in the image's own pixels) has its centre inside a width x height image.
void expect_centres_inside(const std::string& json, double width, double height) {
  const nlohmann::json out = test::read_json_file(json);
  for (const auto& d : out.at("detections")) {
    EXPECT_GE(d.at("cx").get<double>(), 0);
    EXPECT_LE(d.at("cx").get<double>(), width);
    EXPECT_GE(d.at("cy").get<double>(), 0);
    EXPECT_LE(d.at("cy").get<double>(), height);
  }
}

// A finished run of the tiny model, `epochs` long, in `out`; returns its folder.
std::string tiny_run(const Workspace& w, const std::string& out, int epochs) {
  const CliRun run =
      test::run_ragrasp("train " + w.config + " --data " + testing::TinyTrainingSet::get().prepared + " --epochs " +
                        std::to_string(epochs) + " --train-limit 2 --test-limit 1 --detections 0 --out " + out);
  EXPECT_EQ(run.code, 0) << run.output;
  return out + "/tiny-ragt-3-1";
}

std::vector<BadInput> catalogue() {
  using W = const Workspace&;
  using D = const std::string&;
  std::vector<BadInput> rows;
  const auto row = [&](BadInput r) { rows.push_back(std::move(r)); };

  // A full disk: the write fails with the OS's reason, the target is not created, no temporary file stays.
  row({"crash",
       "ExportOntoAFullDisk",
       [](W w, D d) {
         return Invocation{"export " + w.config + " --weights " + w.weights + " --out " + d + "/m.pt --no-check", {}};
       },
       kRefused,
       {"m.pt", "File too large"},
       "ulimit -f 64;",
       [](D d, const CliRun&) { EXPECT_FALSE(fs::exists(d + "/m.pt")); }});
  row({"crash",
       "TrainOntoAFullDisk",
       [](W w, D d) {
         return Invocation{"train " + w.config + " --data " + testing::TinyTrainingSet::get().prepared +
                               " --train-limit 2 --test-limit 1 --out " + d + "/runs",
                           {}};
       },
       kRefused,
       {"ckpt", "File too large"},
       "ulimit -f 2048;",
       [](D d, const CliRun&) { EXPECT_FALSE(fs::exists(d + "/runs/tiny-ragt-3-1/last.ckpt")); }});
  row({"crash",
       "JsonOntoAFullDisk",
       [](W w, D d) {
         return Invocation{evaluate(w.predictions, w.labels, d + "/e.json"), {}};
       },
       kRefused,
       {"e.json", "File too large"},
       "ulimit -f 0;",
       nullptr});

  row({"hang",
       "ThreadsBeyondTheMachine",
       [](W w, D d) {
         return Invocation{detect(w, "--image " + w.image + " --out " + d + "/o.png --threads 100000"), {}};
       },
       kBadFlag,
       {"--threads", "is not allowed"},
       "",
       nullptr});

  // An output that is an input is refused before any work, and the input is left as it was.
  row({"lost-file",
       "ExportOverItsWeights",
       [](W w, D d) {
         const std::string weights = d + "/X.ckpt";
         fs::copy_file(w.weights, weights);
         return Invocation{"export " + w.config + " --weights " + weights + " --out " + weights, {weights}};
       },
       kRefused,
       {"--out", "--weights", "would be overwritten"},
       "",
       nullptr});
  row({"lost-file",
       "DetectOverItsImage",
       [](W w, D d) {
         const std::string image = d + "/A.png";
         fs::copy_file(w.image, image);
         return Invocation{detect(w, "--image " + image + " --out " + image), {image}};
       },
       kRefused,
       {"--out", "--image", "would be overwritten"},
       "",
       nullptr});
  row({"lost-file",
       "InfoOfAFolderOverOneOfItsConfigs",
       [](W w, D d) {
         fs::create_directories(d + "/configs");
         const std::string config = d + "/configs/a.yaml";
         fs::copy_file(w.config, config);
         return Invocation{"info --all --config-dir " + d + "/configs --json " + config, {config}};
       },
       kRefused,
       {"--json", "of --all", "would be overwritten"},
       "",
       nullptr});
  // A smaller synth over a larger one's folder would leave the larger one's scenes beside the new ones, to be
  // prepared (and split) with them: refused before a file is written.
  row({"wrong-score",
       "SynthOverALargerSet",
       [](W, D d) {
         const CliRun first = test::run_ragrasp("synth " + d + "/scenes --sss 2 --nss 2 --mos 0 --threads 1");
         EXPECT_EQ(first.code, 0) << first.output;
         const std::string kept = d + "/scenes/img/single-simple/000000r.png";
         return Invocation{"synth " + d + "/scenes --sss 1 --nss 1 --mos 0 --seed 9", {kept}};
       },
       kRefused,
       {"/scenes holds", "files that this run does not write", "choose an empty folder"},
       "",
       nullptr});
  row({"flags",
       "DetectIntoAFileThatIsNotAnImage",
       [](W w, D d) {
         return Invocation{detect(w, "--image " + w.image + " --out " + d + "/result --json " + d + "/g.json"), {}};
       },
       kRefused,
       {"--out", "not an image file name"},
       "",
       [](D d, const CliRun&) { EXPECT_FALSE(fs::exists(d + "/g.json")); }});
  row({"lost-file",
       "EvaluateOverItsPredictions",
       [](W w, D d) {
         const std::string csv = d + "/P.csv";
         fs::copy_file(w.predictions, csv);
         return Invocation{evaluate(csv, w.labels, csv), {csv}};
       },
       kRefused,
       {"--json", "--predictions", "would be overwritten"},
       "",
       nullptr});
  row({"lost-file",
       "OutputFolderMissing",
       [](W w, D d) {
         return Invocation{evaluate(w.predictions, w.labels, d + "/no/such/e.json"), {}};
       },
       kRefused,
       {"--json", "no such folder"},
       "",
       [](D, const CliRun& run) { EXPECT_EQ(run.output.find("evaluate:"), std::string::npos) << "scored first"; }});
  row({"lost-file",
       "OutputIsAFolder",
       [](W w, D d) {
         return Invocation{evaluate(w.predictions, w.labels, d), {}};
       },
       kRefused,
       {"--json", "is a folder"},
       "",
       nullptr});

  // One box per image, every labelled image counted.
  row({"wrong-score",
       "DuplicateImageRows",
       [](W w, D d) {
         std::string csv = "image,cx,cy,w,h,theta_deg\n";
         for (int i = 0; i < 200; ++i) csv += "a,300,300,5,5,90\n";
         csv += "a,100,100,60,20,0\nb,100,100,60,20,0\nc,100,100,60,20,0\n";
         return Invocation{evaluate(write(d + "/p.csv", csv), w.labels, d + "/e.json"), {}};
       },
       kRefused,
       {"p.csv", "line 3", "a second row for image 'a'", "--duplicates most-confident"},
       "",
       nullptr});
  row({"wrong-score",
       "LabelledImagesWithoutPredictions",
       [](W w, D d) {
         return Invocation{
             evaluate(write(d + "/p.csv", "image,cx,cy,w,h,theta_deg\na,100,100,60,20,0\n"), w.labels, d + "/e.json"),
             {}};
       },
       0,
       {"evaluate: 3 images", "2 labelled images have no prediction and count as wrong"},
       "",
       [](D d, const CliRun&) {
         const nlohmann::json json = test::read_json_file(d + "/e.json");
         EXPECT_EQ(json.at("missing"), 2);
         EXPECT_EQ(json.at("images"), 3);
         EXPECT_NEAR(json.at("angle_sweep").at("30").get<double>(), 1.0 / 3, 1e-12);
       }});

  // Numeric flags mean what they say.
  for (const auto& [name, flag] :
       std::vector<std::pair<std::string, std::string>>{{"ZeroEpochs", "--epochs 0"},
                                                        {"NegativeEpochs", "--epochs -2"},
                                                        {"ZeroBatch", "--batch-size 0"},
                                                        {"NegativeTrainLimit", "--train-limit -1"}})
    row({"wrong-run",
         name,
         [flag = flag](W w, D d) {
           return Invocation{"train " + w.config + " " + flag + " --out " + d, {}};
         },
         kBadFlag,
         {flag.substr(0, flag.find(' ')), "is not allowed"},
         "",
         nullptr});
  for (const auto& [name, flag] :
       std::vector<std::pair<std::string, std::string>>{{"MaxGraspsZero", "--max-grasps 0"},
                                                        {"MaxGraspsNegative", "--max-grasps -5"},
                                                        {"MinConfidenceNan", "--min-confidence nan"}})
    row({"flags",
         name,
         [flag = flag](W w, D d) {
           return Invocation{detect(w, "--image " + w.image + " --out " + d + "/o.png " + flag), {}};
         },
         kBadFlag,
         {flag.substr(0, flag.find(' ')), "is not allowed"},
         "",
         nullptr});
  row({"flags",
       "BenchNoRuns",
       [](W w, D) {
         return Invocation{"bench " + w.config + " --max-runs 0", {}};
       },
       kBadFlag,
       {"--max-runs", "is not allowed"},
       "",
       nullptr});

  row({"wrong-weights",
       "CheckpointWithFlippedBytes",
       [](W w, D d) {
         std::string bytes = test::read_file(w.weights);
         for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 4096; ++i)
           bytes[i] = static_cast<char>(~bytes[i]);
         return Invocation{"detect --config " + w.config + " --weights " + write(d + "/flipped.ckpt", bytes) +
                               " --image " + w.image + " --out " + d + "/o.png",
                           {}};
       },
       kRefused,
       {"flipped.ckpt", "do not match their checksum"},
       "",
       nullptr});
  row({"wrong-weights",
       "CheckpointOfAnotherModel",
       [](W w, D d) {
         return Invocation{"detect --config " + test::kConfigs + "/rast-9.yaml --weights " + w.weights + " --image " +
                               w.image + " --out " + d + "/o.png",
                           {}};
       },
       kRefused,
       {"a checkpoint of TINY-RAGT/3, not of RAST-9"},
       "",
       nullptr});

  // No grasp outside the image it was detected in.
  for (const auto& [name, size] :
       std::vector<std::pair<std::string, cv::Size>>{{"VeryWideImage", {20000, 20}}, {"OnePixelImage", {1, 1}}})
    row({"wrong-geometry",
         name,
         [size = size](W w, D d) {
           cv::imwrite(d + "/in.png", cv::Mat(size, CV_8UC3, cv::Scalar(90, 120, 150)));
           return Invocation{detect(w, "--image " + d + "/in.png --out " + d + "/o.png --json " + d +
                                           "/d.json --max-grasps 20 --min-confidence 0"),
                             {}};
         },
         0,
         {"grasps"},
         "",
         [size = size](D d, const CliRun&) { expect_centres_inside(d + "/d.json", size.width, size.height); }});

  // TXT labels are held to the rules of XML labels.
  for (const auto& [name, content, words] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"EmptyTxtLabels", "", "no grasps"},
           {"NegativeWidthTxtLabel", "100 100 -60 20 0\n", "non-positive side"},
           {"FarCentreTxtLabel", "1e9 100 60 20 0\n", "outside the 416x416 image"}})
    row({"loose-labels",
         name,
         [content = content](W w, D d) {
           fs::create_directories(d + "/labels");
           write(d + "/labels/a.txt", content);
           return Invocation{evaluate(w.predictions, d + "/labels", d + "/e.json"), {}};
         },
         kRefused,
         {"a.txt", words},
         "",
         nullptr});
  row({"loose-labels",
       "MalformedXmlLabel",
       [](W w, D d) {
         fs::create_directories(d + "/labels");
         write(d + "/labels/a.xml", "<annotation><object>");
         return Invocation{evaluate(w.predictions, d + "/labels", d + "/e.json"), {}};
       },
       kRefused,
       {"a.xml", "malformed XML"},
       "",
       nullptr});
  row({"loose-labels",
       "NegativePredictedWidth",
       [](W w, D d) {
         return Invocation{
             evaluate(write(d + "/p.csv", "image,cx,cy,w,h,theta_deg\na,100,100,-60,20,0\n"), w.labels, d + "/e.json"),
             {}};
       },
       kRefused,
       {"p.csv", "line 2", "a negative side"},
       "",
       nullptr});

  // Configs.
  const auto info_of = [](const std::string& yaml) {
    return [yaml](W, D d) { return Invocation{"info " + write(d + "/c.yaml", yaml), {}}; };
  };
  row({"unclear",
       "DuplicateYamlKey",
       info_of("model:\n  name: X\n  anchors: 3\n  anchors: 9\n"),
       kRefused,
       {"c.yaml", "key 'model.anchors' appears twice"},
       "",
       nullptr});
  row({"unclear",
       "AbsurdInputSize",
       info_of("model:\n  name: X\n  input_size: 99999968\n"),
       kRefused,
       {"c.yaml", "model.input_size", "a multiple of 32 from 64 to 4096"},
       "",
       nullptr});
  row({"unclear",
       "BaseWithoutAFileName",
       info_of("base: {file: a.yaml}\nmodel:\n  name: X\n"),
       kRefused,
       {"c.yaml", "key 'base' must name a config file or a list of them"},
       "",
       nullptr});
  row({"unclear",
       "UnknownConfigKey",
       info_of("model:\n  name: X\n  anchros: 9\n"),
       kRefused,
       {"c.yaml", "key 'model.anchros' is not a known key"},
       "",
       nullptr});
  row({"unclear",
       "FolderAsConfig",
       [](W, D d) {
         return Invocation{"info " + d, {}};
       },
       kRefused,
       {"a folder, not a config file"},
       "",
       nullptr});

  // Images.
  row({"unclear",
       "HugePngHeader",
       [](W w, D d) {
         return Invocation{
             detect(w, "--image " + png_header_only(d + "/huge.png", 100000, 100000) + " --out " + d + "/o.png"), {}};
       },
       kRefused,
       {"huge.png: 100000 x 100000 pixels", "it would need 27.9 GiB"},
       "",
       nullptr});
  row({"unclear",
       "CorruptImage",
       [](W w, D d) {
         return Invocation{detect(w, "--image " + write(d + "/bad.png", "not a png") + " --out " + d + "/o.png"), {}};
       },
       kRefused,
       {"bad.png", "not a readable image"},
       "",
       nullptr});
  row({"unclear",
       "MissingWeights",
       [](W w, D d) {
         return Invocation{"export " + w.config + " --weights " + d + "/none.ckpt --out " + d + "/m.pt", {}};
       },
       kRefused,
       {"none.ckpt", "no such weights file"},
       "",
       nullptr});

  // A run whose last checkpoint went missing says so, rather than that it never completed an epoch.
  row({"unclear",
       "ResumeWithoutLastCheckpoint",
       [](W w, D d) {
         const std::string run = tiny_run(w, d, 1);
         fs::remove(run + "/last.ckpt");
         return Invocation{"train --resume " + run + " --epochs 2",
                           {run + "/epochs.csv", run + "/best.ckpt", run + "/config.yaml"}};
       },
       kRefused,
       {"last.ckpt: no such checkpoint, though", "epochs.csv records completed epochs"},
       "",
       nullptr});
  // Killed in epoch 1 after its row of epochs.csv and before last.ckpt: no epoch completed, and the run says so
  // instead of asking whether a checkpoint was moved.
  row({"unclear",
       "ResumeOfARunKilledInItsFirstEpoch",
       [](W w, D d) {
         const std::string run = tiny_run(w, d, 1);
         fs::remove(run + "/last.ckpt");
         fs::remove(run + "/best.ckpt");
         return Invocation{"train --resume " + run, {run + "/epochs.csv", run + "/config.yaml"}};
       },
       kRefused,
       {"last.ckpt: no such checkpoint: the run has not completed an epoch; start it again"},
       "",
       nullptr});
  // A resumed run cannot be cut below the epochs it has done, and its config keeps its length.
  row({"flags",
       "ResumeToFewerEpochsThanDone",
       [](W w, D d) {
         const std::string run = tiny_run(w, d, 2);
         return Invocation{"train --resume " + run + " --epochs 1",
                           {run + "/config.yaml", run + "/epochs.csv", run + "/last.ckpt", run + "/best.ckpt"}};
       },
       kRefused,
       {"tiny-ragt-3-1", "--epochs 1 is fewer than the 2 epochs the run has done"},
       "",
       nullptr});
  // --split chooses how --folds splits: alone it would train an ordinary run without saying so.
  row({"flags",
       "SplitWithoutFolds",
       [](W w, D d) {
         return Invocation{"train " + w.config + " --data " + testing::TinyTrainingSet::get().prepared +
                               " --split object --out " + d + "/runs",
                           {}};
       },
       kNeedsAnotherFlag,
       {"--split requires --folds"},
       "",
       [](D d, const CliRun&) { EXPECT_FALSE(fs::exists(d + "/runs")); }});
  // A flag of another of evaluate's modes is refused by name, not dropped: --labels with --checkpoint scored the
  // run's own test images, not those labels.
  row({"flags",
       "EvaluateACheckpointAgainstOtherLabels",
       [](W w, D d) {
         return Invocation{"evaluate --checkpoint " + w.weights + " --labels " + w.labels + " --json " + d + "/e.json",
                           {}};
       },
       kBadFlag,
       {"--labels is not for --checkpoint"},
       "",
       [](D d, const CliRun&) { EXPECT_FALSE(fs::exists(d + "/e.json")); }});
  row({"flags",
       "EvaluatePredictionsWithAModelsFlags",
       [](W w, D d) {
         return Invocation{evaluate(w.predictions, w.labels, d + "/e.json") + " --precision int8 --nms-iou 0.3", {}};
       },
       kBadFlag,
       {"--nms-iou, --precision are not for --predictions"},
       "",
       [](D d, const CliRun&) { EXPECT_FALSE(fs::exists(d + "/e.json")); }});
  row({"flags",
       "EmptyOutputFolder",
       [](W w, D) {
         return Invocation{"train " + w.config + " --data " + testing::TinyTrainingSet::get().prepared + " --out ''",
                           {}};
       },
       kRefused,
       {"--out: an empty path"},
       "",
       nullptr});
  // A cross-validation plan edited to no folds: refused on resume, naming the plan, not reported as 0 folds.
  row({"wrong-run",
       "CrossValidationPlanWithoutFolds",
       [](W w, D d) {
         const std::string dir = d + "/cv";
         fs::create_directories(dir);
         fs::copy_file(w.config, dir + "/config.yaml");
         const nlohmann::json plan = {{"folds", 0},
                                      {"split", "image"},
                                      {"seed", 42},
                                      {"validation_share", 0.1},
                                      {"data", testing::TinyTrainingSet::get().prepared},
                                      {"train_limit", 2},
                                      {"test_limit", 1},
                                      {"augment", true}};
         write(dir + "/folds.json", plan.dump());
         return Invocation{"train --resume " + dir, {dir + "/folds.json", dir + "/config.yaml"}};
       },
       kRefused,
       {"folds.json: not a cross-validation plan", "'folds' is 0, not at least 2"},
       "",
       [](D d, const CliRun&) { EXPECT_FALSE(fs::exists(d + "/cv/fold-1")); }});
  return rows;
}

class Catalogue : public ::testing::TestWithParam<BadInput> {};

TEST_P(Catalogue, RefusedClearlyAndNothingLost) {
  const BadInput& c = GetParam();
  const std::string dir = test::fresh_temp_dir("catalogue", c.kind + "_" + c.name);
  const Invocation call = c.build(Workspace::get(), dir);
  std::map<std::string, std::string> before;
  for (const std::string& file : call.unchanged) before[file] = test::read_file(file);
  const CliRun run = test::run_ragrasp(call.args, c.shell);
  EXPECT_EQ(run.code, c.code) << run.output;
  for (const std::string& word : c.words)
    EXPECT_NE(run.output.find(word), std::string::npos) << word << "\n" << run.output;
  for (const char* leak : {"Exception raised from", "terminate called", "Aborted", "what():"})
    EXPECT_EQ(run.output.find(leak), std::string::npos) << run.output;
  for (const auto& [file, bytes] : before) EXPECT_EQ(test::read_file(file), bytes) << file << " changed";
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << entry.path() << " left behind";
  if (c.after) c.after(dir, run);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(BadInputs, Catalogue, ::testing::ValuesIn(catalogue()),
                         [](const ::testing::TestParamInfo<BadInput>& info) {
                           std::string kind = info.param.kind;
                           for (char& ch : kind)
                             if (ch == '-') ch = '_';
                           return kind + "_" + info.param.name;
                         });

// Every class of the hardening issue has rows; the counts are printed for the record.
TEST(Catalogue, EveryClassHasRows) {
  std::map<std::string, int> per_kind;
  for (const BadInput& c : catalogue()) ++per_kind[c.kind];
  for (const char* kind : {"crash", "hang", "lost-file", "wrong-score", "wrong-run", "wrong-weights", "wrong-geometry",
                           "loose-labels", "flags", "unclear"})
    EXPECT_GT(per_kind[kind], 0) << kind;
  for (const auto& [kind, n] : per_kind) std::cout << kind << ": " << n << " rows\n";
}

}  // namespace
}  // namespace ragrasp
