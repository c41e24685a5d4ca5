#pragma once
// Data-parallel training as torch's DistributedDataParallel does it, on torch's own engine: c10d's Reducer
// all-reduces the gradients in buckets (1 MB first, then 25 MB, in the reverse order of the parameters) from
// autograd hooks while backward runs, and averages them; the gradients are views of the buckets
// (gradient_as_bucket_view: nothing is copied into them and back; the step zeroes them in place). Every rank
// starts from rank 0's weights, and rank 0's buffers (BatchNorm's running statistics) are broadcast before
// every forward pass, so all ranks hold the same model. With train.sync_batchnorm, BatchNorm uses the global
// batch's statistics instead (models/batch_norm.h), reduced across the ranks forward and backward, and the
// buffers need no broadcast. The step itself (ragrasp/train/train_step.h) makes the average the gradient of the
// whole global batch. c10d's Logger times the backward's communication.
#include <torch/torch.h>

#include <memory>

#include "models/grasp_net.h"
#include "ragrasp/runtime/distributed.h"

namespace c10d {
class Reducer;
class Logger;
}  // namespace c10d

namespace ragrasp {

class DataParallel {
 public:
  // Broadcasts rank 0's parameters and buffers into `net` (already on its device), then builds the Reducer.
  DataParallel(std::shared_ptr<ProcessGroup> group, models::GraspNet net, bool sync_batchnorm);
  ~DataParallel();

  ProcessGroup& group() { return *group_; }
  int world_size() const { return group_->size(); }

  // Rank 0's parameters and buffers into every rank's copy of `model` (the net, or its weight average).
  void broadcast_weights(models::GraspNet& model, const std::string& what);

  // Around one training step: before the forward pass (rank 0's buffers, the Reducer's bookkeeping and its
  // bucket order, learnt from the first backward), and after it with its output (the Reducer then waits for the
  // gradients of the parameters that output depends on: RAGT-3/3 holds 0.46 M parameters its head leaves
  // unused (`ragrasp info`), whose gradients stay undefined as in one process).
  void before_forward();
  void before_backward(const torch::Tensor& output);

  // c10d's running means over the steps so far, in seconds: backward's communication and how much of it
  // overlapped backward's computation. 0 before a step has run.
  struct Timing {
    double backward_comm = 0, overlap = 0;
  };
  Timing timing();

 private:
  std::shared_ptr<ProcessGroup> group_;
  models::GraspNet net_;
  std::vector<torch::Tensor> buffers_;  // broadcast before each forward pass (empty with synchronised BatchNorm)
  std::shared_ptr<c10d::Reducer> reducer_;
  std::shared_ptr<c10d::Logger> logger_;
};

}  // namespace ragrasp
