#pragma once
// A model on a test split (docs/method.md §5): the single most confident box of each image against all of
// its labels, collected by subset under the paper's codes (SSS, NSS, MOS).
#include <torch/torch.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "datasets/prepare.h"
#include "models/grasp_net.h"
#include "ragrasp/core/metric.h"
#include "ragrasp/deploy/inference_engine.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

struct EvalOptions {
  int batch_size = 8;
  int workers = 1;
  // How evaluate_checkpoint runs the model: by default the optimised TorchScript path. The functions that take a
  // GraspNet run it eagerly on inference.device, as the trainer does between epochs.
  InferenceOptions inference{};
  // Average each image's raw output with those of its three flips (ragrasp/ram/flip_average.h): four passes
  // per image, ragrasp's test-time augmentation, not the paper's method. Unset: the functions that take a
  // GraspNet run one pass, evaluate_checkpoint what the checkpoint's config says (model.flip_average).
  std::optional<bool> flip_average;
  // evaluate_checkpoint: score the raw weights that a run's last.ckpt keeps beside their moving average
  // (train.ema_decay) instead of the average; a run folder then names its last.ckpt.
  bool raw_weights = false;
};

// The raw head output [N, 6k, Hg, Wg] of a batch of model-ready images.
using RawForward = std::function<torch::Tensor(const torch::Tensor& images)>;

// The most confident grasp of each sample, in the samples' order (the model is put in eval mode). `forward`
// is run as it is (an InferenceEngine averages over flips by its own options); `net`, flip-averaged when
// options.flip_average says so.
std::vector<Detection> best_detections(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                       const AnchorConfig& anchors, const EvalOptions& options);
std::vector<Detection> best_detections(const RawForward& forward, const std::vector<PreparedSample>& samples,
                                       const AnchorConfig& anchors, const EvalOptions& options);

MetricAccumulator evaluate_model(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                 const AnchorConfig& anchors, const EvalOptions& options);

// Each sample flip-averaged (whatever options.flip_average says) and, from the unflipped view of the same
// four passes, in one pass: what the model predicts with model.flip_average and without it, for the price of
// the first. The one-pass boxes are those of best_detections without flips, up to the rounding of a batch
// four times the size.
struct FlipAveragedDetections {
  std::vector<Detection> averaged, single_pass;
};
FlipAveragedDetections flip_averaged_detections(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                                const AnchorConfig& anchors, const EvalOptions& options);
struct FlipAveragedScores {
  MetricAccumulator averaged, single_pass;
};
FlipAveragedScores evaluate_model_flip_averaged(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                                const AnchorConfig& anchors, const EvalOptions& options);

// Draws `count` samples spread over the list (every subset gets its share), the labels thin and grey, the
// most confident grasp in the paper's colours, into <dir>/<subset>_<stem>.png, enlarged to at least
// 416 pixels. Returns the files written.
std::vector<std::string> write_detection_images(models::GraspNet& net, const std::vector<PreparedSample>& samples,
                                                const AnchorConfig& anchors, const std::string& dir, int count,
                                                const EvalOptions& options);

// The same metric for a ragrasp checkpoint: `run_or_file` is a run folder (its best.ckpt and
// config.yaml) or a checkpoint file (the config beside it, else the one stored in it). `data` is a
// prepared set, all of whose test images are scored; empty: the run's own test images (the data set and
// test limit recorded in its run.json).
struct CheckpointEvaluation {
  std::string checkpoint, model, data;
  std::string engine;  // how the model ran (InferenceEngine::description)
  std::string images;  // which images of `data` were scored
  int epoch = 0;
  MetricAccumulator metric;
  std::vector<Detection> best;                // each scored image's most confident grasp, in the order of the images
  Precision precision = Precision::kFloat32;  // what the engine ran in
  bool flip_average = false;                  // whether each image was averaged with its flips
  bool raw_weights = false;                   // whether the raw weights beside an average were scored
};
// The checkpoint a run folder (its best.ckpt) or a file names; throws std::runtime_error when there is none.
std::string checkpoint_of_run(const std::string& run_or_file);

// With `whole_set`, every image of `data` is scored (train and test: a cross-dataset evaluation); else its
// test images, or for a run's own data the run's test images (ragrasp/io/run_split.h: a fold's, for a fold).
CheckpointEvaluation evaluate_checkpoint(const std::string& run_or_file, const std::string& data,
                                         const EvalOptions& options, bool whole_set = false);

}  // namespace ragrasp
