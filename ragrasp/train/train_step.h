#pragma once
// One optimisation step of a training run, as its config describes it: the batch at the epoch's input size
// (train.progressive), the anchor targets of its labels (train.assignment, train.label_weights), the forward pass under
// the configured precision (fp32 for the first train.fp32_epochs epochs), the loss (three terms, four with
// train.lambda_rank), backward, gradient clipping, AdamW at the scheduled learning rate, and the update of the weight
// average (train.ema_decay), the last three in one pass over each parameter (parameter_update.h). The trainer runs it
// for every batch; `ragrasp bench` times the same step.
//
// The net, its average and the images are channels-last (ragrasp/runtime/device.h) on every device: on the CPU
// oneDNN's training convolutions run faster so (docs/speed.md), and the arithmetic is the same up to
// rounding.
//
// Data-parallel (a process group given): each rank runs its share of the global batch; the loss's means divide by
// the counts of the whole global batch and the Reducer's averaged gradients are scaled back to their sum, so
// every rank takes the step one process would take on the whole batch, and the reported losses are the batch's.
#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <memory>

#include "models/grasp_net.h"
#include "ragrasp/core/config.h"
#include "ragrasp/io/grasp_batches.h"
#include "ragrasp/ram/anchor_coder.h"
#include "ragrasp/runtime/distributed.h"
#include "ragrasp/train/data_parallel.h"

namespace ragrasp {

// The phases of a step, profiler ranges (what `ragrasp bench --profile` splits a step's time by), in the order
// the step runs them.
namespace step_phase {
inline constexpr const char* kTargets = "train_step::targets";  // the labels' anchor targets
inline constexpr const char* kForward = "train_step::forward";  // the net and the loss
inline constexpr const char* kBackward = "train_step::backward";
inline constexpr const char* kClip = "train_step::clip";  // the gradients' norm, clipping's factor
// AdamW, with clipping's factor and the weight average's parameters in the same pass (parameter_update.h)
inline constexpr const char* kOptimizer = "train_step::optimizer";
inline constexpr const char* kWeightAverage = "train_step::weight_average";  // the average's buffers
inline constexpr std::array<const char*, 6> kAll = {kTargets, kForward, kBackward, kClip, kOptimizer, kWeightAverage};
}  // namespace step_phase

// The loss terms of one step (means over its batch) and the learning rate it ran at.
struct StepLosses {
  double total = 0, pos = 0, neg = 0, reg = 0, rank = 0;  // rank: 0 unless train.lambda_rank > 0
  double lr = 0;
  double images = 0;  // in the (global) batch
};

class TrainStep {
 public:
  // Trains `net` in place on `device`; `average`, when defined, is the moving average of its weights. Both are
  // moved to `device`. `steps_per_epoch` fixes the schedule's length (train.epochs epochs of it). The config's
  // precision must be one the device runs (ragrasp/runtime/mixed_precision.h: precision_for).
  TrainStep(const Config& config, models::GraspNet net, models::GraspNet average, const torch::Device& device,
            std::int64_t steps_per_epoch, std::shared_ptr<ProcessGroup> group = nullptr);

  // One step on `batch`, step number `step` (0-based, over the whole run) of epoch `epoch` (1-based). Throws
  // std::runtime_error when the loss is not finite.
  StepLosses run(const Batch& batch, int epoch, std::int64_t step);

  // The precision of epoch `epoch`'s forward passes.
  Precision precision(int epoch) const;
  // The input size epoch `epoch` trains at: train.progressive's for its first epochs, else the model's.
  ImageSize input_size(int epoch) const;

  torch::optim::AdamW& optimizer() { return *optimizer_; }
  // After loading a checkpoint into the net, its average and the optimiser (read onto the CPU, in the layout
  // they were saved in): puts them back on the device, in the training layout.
  void place_loaded_state();

  // The data-parallel engine, or null in a process of its own.
  DataParallel* data_parallel() { return parallel_.get(); }

 private:
  // The net and its average on the device, channels-last.
  void place_net();

  TrainConfig train_;
  AnchorConfig anchors_;
  models::GraspNet net_, average_;
  torch::Device device_;
  std::int64_t total_steps_;
  std::unique_ptr<torch::optim::AdamW> optimizer_;
  std::unique_ptr<DataParallel> parallel_;
};

}  // namespace ragrasp
