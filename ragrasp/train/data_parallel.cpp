#include "ragrasp/train/data_parallel.h"

#include <torch/csrc/distributed/c10d/logger.hpp>
#include <torch/csrc/distributed/c10d/reducer.hpp>

#include <cstdint>
#include <unordered_map>

#include "models/batch_norm.h"

namespace ragrasp {

namespace {

// torch's DistributedDataParallel defaults: a small first bucket, so that communication starts early.
constexpr std::size_t kFirstBucketBytes = 1024 * 1024;
constexpr std::size_t kBucketBytes = 25 * 1024 * 1024;

// The sum over the ranks as an autograd function: the backward pass sums the ranks' gradients.
struct AllReduceSum : torch::autograd::Function<AllReduceSum> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& t, ProcessGroup* group) {
    ctx->saved_data["group"] = reinterpret_cast<std::int64_t>(group);
    torch::Tensor sum = t.detach().clone();
    group->all_reduce_sum({sum}, "synchronising BatchNorm's statistics");
    return sum;
  }
  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    auto* group = reinterpret_cast<ProcessGroup*>(ctx->saved_data["group"].toInt());
    torch::Tensor sum = grads[0].contiguous().clone();
    group->all_reduce_sum({sum}, "synchronising BatchNorm's gradients");
    return {sum, torch::Tensor()};
  }
};

class GroupBatchNormSync : public models::BatchNormSync {
 public:
  explicit GroupBatchNormSync(std::shared_ptr<ProcessGroup> group) : group_(std::move(group)) {}
  torch::Tensor all_reduce_sum(const torch::Tensor& t) override { return AllReduceSum::apply(t, group_.get()); }

 private:
  std::shared_ptr<ProcessGroup> group_;
};

std::vector<torch::Tensor> weights_of(models::GraspNet& model) {
  std::vector<torch::Tensor> tensors;
  for (const torch::Tensor& p : model->parameters()) tensors.push_back(p);
  for (const torch::Tensor& b : model->buffers()) tensors.push_back(b);
  return tensors;
}

}  // namespace

DataParallel::DataParallel(std::shared_ptr<ProcessGroup> group, models::GraspNet net, bool sync_batchnorm)
    : group_(std::move(group)), net_(std::move(net)) {
  broadcast_weights(net_, "broadcasting rank 0's initial weights");
  if (sync_batchnorm)
    models::set_batchnorm_sync(*net_, std::make_shared<GroupBatchNormSync>(group_));
  else
    for (const torch::Tensor& b : net_->buffers()) buffers_.push_back(b);
  std::vector<torch::Tensor> params;
  std::unordered_map<std::size_t, std::string> names;
  for (const auto& item : net_->named_parameters())
    if (item.value().requires_grad()) {
      names[params.size()] = item.key();
      params.push_back(item.value());
    }
  auto [buckets, limits] = c10d::compute_bucket_assignment_by_size(params, {kFirstBucketBytes, kBucketBytes},
                                                                   std::vector<bool>(params.size(), false));
  // The last parameters' gradients come first in backward.
  std::reverse(buckets.begin(), buckets.end());
  std::reverse(limits.begin(), limits.end());
  reducer_ = std::make_shared<c10d::Reducer>(
      params, buckets, limits, group_->c10d_group(), std::vector<bool>(params.size(), false), kBucketBytes,
      /*find_unused_parameters=*/true, /*gradient_as_bucket_view=*/true, names, kFirstBucketBytes);
  logger_ = std::make_shared<c10d::Logger>(reducer_);
  reducer_->set_logger(logger_);
  logger_->set_construction_data_and_log("GraspNet", {}, -1, /*broadcast_buffers=*/!sync_batchnorm, sync_batchnorm,
                                         /*static_graph=*/false);
  reducer_->set_ddp_runtime_logging_sample_rate(1);
}

DataParallel::~DataParallel() = default;

void DataParallel::broadcast_weights(models::GraspNet& model, const std::string& what) {
  torch::NoGradGuard no_grad;
  group_->broadcast_from_rank0(weights_of(model), what);
}

void DataParallel::before_forward() {
  if (torch::GradMode::is_enabled()) {
    logger_->set_runtime_stats_and_log();
    reducer_->rebuild_buckets();
    reducer_->prepare_for_forward();
  }
  if (!buffers_.empty()) {
    torch::NoGradGuard no_grad;
    group_->broadcast_from_rank0(buffers_, "broadcasting rank 0's BatchNorm statistics");
  }
}

void DataParallel::before_backward(const torch::Tensor& output) { reducer_->prepare_for_backward({output}); }

DataParallel::Timing DataParallel::timing() {
  const at::DDPLoggingData data = logger_->get_ddp_logging_data();
  const auto seconds = [&](const char* key) {
    const auto it = data.ints_map.find(key);
    return it == data.ints_map.end() ? 0.0 : static_cast<double>(it->second) * 1e-9;
  };
  return {seconds("avg_backward_comm_time"), seconds("avg_backward_compute_comm_overlap_time")};
}

}  // namespace ragrasp
