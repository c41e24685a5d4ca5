#include "models/batch_norm.h"

#include <ostream>

#include "models/batch_norm_silu.h"

namespace ragrasp::models {

SyncableBatchNorm2d batch_norm(int64_t channels) {
  return SyncableBatchNorm2d(torch::nn::BatchNorm2dOptions(channels).momentum(0.1).eps(1e-5));
}

SyncableBatchNorm2dImpl::SyncableBatchNorm2dImpl(const torch::nn::BatchNorm2dOptions& options) : options(options) {
  reset();
}

void SyncableBatchNorm2dImpl::reset() {
  const int64_t c = options.num_features();
  if (options.affine()) {
    weight = register_parameter("weight", torch::ones({c}));
    bias = register_parameter("bias", torch::zeros({c}));
  }
  if (options.track_running_stats()) {
    running_mean = register_buffer("running_mean", torch::zeros({c}));
    running_var = register_buffer("running_var", torch::ones({c}));
    num_batches_tracked = register_buffer("num_batches_tracked", torch::zeros({}, torch::kLong));
  }
}

double SyncableBatchNorm2dImpl::count_batch() {
  num_batches_tracked.add_(1);
  return options.momentum() ? *options.momentum() : 1.0 / num_batches_tracked.item<double>();
}

torch::Tensor SyncableBatchNorm2dImpl::forward_silu(const torch::Tensor& x) {
  if (is_training() && options.affine() && options.track_running_stats() && batch_norm_silu_applies(x))
    return batch_norm_silu_training(x, weight, bias, running_mean, running_var, count_batch(), options.eps(),
                                    sync.get());
  return torch::silu(forward(x));
}

torch::Tensor SyncableBatchNorm2dImpl::forward(const torch::Tensor& x) {
  if (!sync || !is_training()) {
    // What torch::nn::BatchNorm2d does.
    const double momentum = is_training() && options.track_running_stats() ? count_batch() : 0.0;
    return torch::batch_norm(x, weight, bias, running_mean, running_var,
                             is_training() || !options.track_running_stats(), momentum, options.eps(),
                             at::globalContext().userEnabledCuDNN());
  }
  TORCH_CHECK(x.dim() == 4, "batch_norm: expected a 4-d input, got ", x.sizes());
  const int64_t c = x.size(1);
  // Statistics in float32 at least, whatever autocast gave the input.
  const auto xf = x.to(torch::promote_types(x.scalar_type(), torch::kFloat));
  const auto local = static_cast<double>(x.numel() / c);
  const auto stats = sync->all_reduce_sum(
      torch::cat({xf.sum({0, 2, 3}), xf.square().sum({0, 2, 3}), torch::full({1}, local, xf.options())}));  // [2C + 1]
  const double n = stats[2 * c].item<double>();
  const auto mean = stats.narrow(0, 0, c) / n;
  const auto var = (stats.narrow(0, c, c) / n - mean.square()).clamp_min(0);
  if (options.track_running_stats()) {
    torch::NoGradGuard no_grad;
    const double m = count_batch();
    running_mean.mul_(1 - m).add_(mean.detach(), m);
    running_var.mul_(1 - m).add_(var.detach() * (n / std::max(n - 1, 1.0)), m);
  }
  const auto shape = std::vector<int64_t>{1, c, 1, 1};
  auto y = (xf - mean.view(shape)) * torch::rsqrt(var.view(shape) + options.eps());
  if (options.affine()) y = y * weight.view(shape) + bias.view(shape);
  return y.to(x.scalar_type());
}

void SyncableBatchNorm2dImpl::pretty_print(std::ostream& stream) const {
  stream << std::boolalpha << "torch::nn::BatchNorm2d(" << options.num_features() << ", eps=" << options.eps()
         << ", momentum=" << options.momentum().value_or(0.1) << ", affine=" << options.affine()
         << ", track_running_stats=" << options.track_running_stats() << ")";
}

int set_batchnorm_sync(torch::nn::Module& model, const std::shared_ptr<BatchNormSync>& sync) {
  int reached = 0;
  for (const auto& m : model.modules(/*include_self=*/true))
    if (auto* bn = dynamic_cast<SyncableBatchNorm2dImpl*>(m.get())) bn->sync = sync, ++reached;
  return reached;
}

}  // namespace ragrasp::models
