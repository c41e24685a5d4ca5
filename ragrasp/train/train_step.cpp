#include "ragrasp/train/train_step.h"

#include <ATen/record_function.h>
#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "ragrasp/core/label_weighting.h"
#include "ragrasp/core/lr_schedule.h"
#include "ragrasp/ram/grasp_loss.h"
#include "ragrasp/runtime/device.h"
#include "ragrasp/runtime/mixed_precision.h"
#include "ragrasp/train/parameter_update.h"
#include "ragrasp/train/weight_average.h"

namespace ragrasp {

TrainStep::TrainStep(const Config& config, models::GraspNet net, models::GraspNet average, const torch::Device& device,
                     std::int64_t steps_per_epoch, std::shared_ptr<ProcessGroup> group)
    : train_(config.train),
      anchors_(anchor_config_of(config.model)),
      net_(std::move(net)),
      average_(std::move(average)),
      device_(device),
      total_steps_(steps_per_epoch * config.train.epochs) {
  anchors_.assignment = train_.assignment;
  place_net();
  if (group) parallel_ = std::make_unique<DataParallel>(std::move(group), net_, train_.sync_batchnorm);
  const OptimizerConfig& o = train_.optimizer;
  optimizer_ = std::make_unique<torch::optim::AdamW>(
      net_->parameters(),
      torch::optim::AdamWOptions(o.lr).betas({o.beta1, o.beta2}).eps(o.eps).weight_decay(o.weight_decay));
}

Precision TrainStep::precision(int epoch) const {
  return epoch <= train_.fp32_epochs ? Precision::kFloat32 : train_.precision;
}

ImageSize TrainStep::input_size(int epoch) const {
  return epoch <= train_.progressive.epochs ? train_.progressive.input_size : anchors_.input_size;
}

void TrainStep::place_net() {
  net_->to(device_);
  to_channels_last(*net_);
  if (average_) {
    average_->to(device_);
    to_channels_last(*average_);
  }
}

void TrainStep::place_loaded_state() {
  place_net();
  for (auto& [key, state] : optimizer_->state()) {
    auto& s = static_cast<torch::optim::AdamWParamState&>(*state);
    s.exp_avg(s.exp_avg().to(device_));
    s.exp_avg_sq(s.exp_avg_sq().to(device_));
    if (s.max_exp_avg_sq().defined()) s.max_exp_avg_sq(s.max_exp_avg_sq().to(device_));
  }
}

StepLosses TrainStep::run(const Batch& model_size_batch, int epoch, std::int64_t step) {
  // A smaller epoch: the images, labels and anchor sizes scaled alike, so that the regression targets mean what
  // they mean at the model's size.
  const ImageSize size = input_size(epoch);
  const bool smaller = size != anchors_.input_size;
  Batch scaled;
  AnchorConfig anchors = anchors_;
  if (smaller) {
    scaled = resized(model_size_batch, size);
    const double scale = static_cast<double>(size.width) / anchors_.input_size.width;
    anchors.anchor_w *= scale, anchors.anchor_h *= scale, anchors.input_size = size;
  }
  const Batch& batch = smaller ? scaled : model_size_batch;
  std::vector<std::vector<float>> weights;
  if (train_.label_weights.enabled)
    for (std::size_t b = 0; b < batch.labels.size(); ++b)
      weights.push_back(label_weights(batch.centre_offsets[b], batch.labels[b].size(), train_.label_weights,
                                      fmt::format("training image {} of the batch", b + 1)));
  AnchorTargets targets;
  {
    RECORD_USER_SCOPE(step_phase::kTargets);
    targets = encode_targets(batch.labels, anchors, train_.label_weights.enabled ? &weights : nullptr);
  }
  // A rank's stand-in image (a short last batch) counts nothing.
  const double share = batch.counted ? 1.0 : 0.0;
  LossCounts counts;
  if (parallel_) {
    const LossCounts mine = loss_counts(targets);
    auto global =
        torch::tensor({share * mine.positives, share * mine.negatives, share * mine.ranked_images}, torch::kDouble);
    parallel_->group().all_reduce_sum({global}, fmt::format("step {}: counting the batch's anchors", step + 1));
    counts = {global[0].item<double>(), global[1].item<double>(), global[2].item<double>()};
    parallel_->before_forward();
  }
  torch::Tensor raw;
  LossTerms terms;
  {
    RECORD_USER_SCOPE(step_phase::kForward);
    {
      AutocastScope autocast(precision(epoch), device_);
      raw = net_->forward(batch.images.to(device_).contiguous(torch::MemoryFormat::ChannelsLast));
    }
    terms = grasp_loss(raw.to(torch::kFloat), targets, train_.loss, parallel_ ? &counts : nullptr);
  }
  StepLosses out;
  out.lr = scheduled_lr(train_.optimizer.lr, train_.schedule, step, total_steps_);
  for (auto& group : optimizer_->param_groups()) static_cast<torch::optim::AdamWOptions&>(group.options()).lr(out.lr);
  {
    RECORD_USER_SCOPE(step_phase::kBackward);
    if (parallel_) {
      // The gradients are views of the Reducer's buckets (no copy into them and back): zeroed in place, since
      // the optimizer's zero_grad would detach them.
      for (torch::Tensor& p : net_->parameters())
        if (p.grad().defined()) p.mutable_grad().zero_();
      parallel_->before_backward(raw);
      // The Reducer averages over the ranks: times the world size, the gradients add up to the global batch's.
      (terms.total * (share * parallel_->world_size())).backward();
    } else {
      optimizer_->zero_grad();
      terms.total.backward();
    }
  }
  float gradient_scale = 1.0f;
  if (train_.optimizer.clip_grad_norm > 0) {
    RECORD_USER_SCOPE(step_phase::kClip);
    gradient_scale = clip_factor(net_->parameters(), train_.optimizer.clip_grad_norm);
  }
  {
    RECORD_USER_SCOPE(step_phase::kOptimizer);
    if (average_) {
      const AverageStep averaging = average_step(average_, net_, train_.ema_decay, step);
      update_parameters(*optimizer_, gradient_scale, &averaging);
    } else {
      update_parameters(*optimizer_, gradient_scale, nullptr);
    }
  }
  if (average_) {
    RECORD_USER_SCOPE(step_phase::kWeightAverage);
    update_averaged_buffers(average_, net_, train_.ema_decay, step);
  }
  auto reported =
      torch::stack({terms.total, terms.pos, terms.neg, terms.reg, terms.rank}).detach().to(torch::kCPU, torch::kDouble);
  reported = torch::cat(
      {reported * share, torch::tensor({share * static_cast<double>(batch.indices.size())}, torch::kDouble)});
  if (parallel_) parallel_->group().all_reduce_sum({reported}, fmt::format("step {}: adding up the losses", step + 1));
  out.total = reported[0].item<double>();
  if (!std::isfinite(out.total))
    throw std::runtime_error(fmt::format("the loss is {} (lower the learning rate?)", out.total));
  out.pos = reported[1].item<double>(), out.neg = reported[2].item<double>(), out.reg = reported[3].item<double>();
  out.rank = reported[4].item<double>();
  out.images = reported[5].item<double>();
  return out;
}

}  // namespace ragrasp
