#pragma once
// The BatchNorm of every block: torch::nn::BatchNorm2d, with PyTorch's defaults (momentum 0.1, eps 1e-5), which
// data-parallel training can synchronise (train.sync_batchnorm): given a BatchNormSync, a training forward pass
// normalises with the mean and (biased) variance of the whole global batch, reduced across the ranks, and updates
// the running statistics with them (the unbiased variance of the global batch), as PyTorch's SyncBatchNorm does.
// In eval mode, or without a sync, it computes what torch::nn::BatchNorm2d computes (the same aten::batch_norm);
// its parameter and buffer names are the same, so checkpoints and TorchScript archives are unchanged.
#include <torch/torch.h>

#include <memory>

namespace ragrasp::models {

class BatchNormSync {
 public:
  virtual ~BatchNormSync() = default;
  // The element-wise sum of `t` over the ranks, differentiable: its gradient is the sum of the ranks' gradients.
  virtual torch::Tensor all_reduce_sum(const torch::Tensor& t) = 0;
};

// torch::nn::BatchNorm2d's parameters, buffers, options and eval-mode arithmetic under its names. (A subclass of
// torch::nn::BatchNorm2dImpl would not link: LibTorch does not export the template base class it derives from.)
class SyncableBatchNorm2dImpl : public torch::nn::Cloneable<SyncableBatchNorm2dImpl> {
 public:
  explicit SyncableBatchNorm2dImpl(const torch::nn::BatchNorm2dOptions& options);
  void reset() override;
  torch::Tensor forward(const torch::Tensor& x);
  // silu(forward(x)), in one fused function (models/batch_norm_silu.h) when training on an activation it takes,
  // synchronised or not.
  torch::Tensor forward_silu(const torch::Tensor& x);
  void pretty_print(std::ostream& stream) const override;

  torch::nn::BatchNorm2dOptions options;
  torch::Tensor weight, bias;                                    // undefined unless options.affine()
  torch::Tensor running_mean, running_var, num_batches_tracked;  // undefined unless track_running_stats()
  std::shared_ptr<BatchNormSync> sync;                           // null: the statistics of this rank's batch

 private:
  // Counts a training batch and returns the running statistics' momentum for it (a cumulative average when
  // options.momentum() is unset, as PyTorch's BatchNorm).
  double count_batch();
};
TORCH_MODULE(SyncableBatchNorm2d);

SyncableBatchNorm2d batch_norm(int64_t channels);

// Gives every BatchNorm of `model` the sync (null: none). Returns how many it reached.
int set_batchnorm_sync(torch::nn::Module& model, const std::shared_ptr<BatchNormSync>& sync);

}  // namespace ragrasp::models
