#include "ragrasp/io/grasp_batches.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <thread>

#include "datasets/split.h"
#include "datasets/synth_random.h"
#include "ragrasp/core/files.h"
#include "ragrasp/io/image_tensor.h"

namespace ragrasp {

// SplitMix64's finaliser: nearby inputs (epoch 1, 2, ...) give unrelated seeds.
std::uint64_t epoch_seed(std::uint64_t seed, int epoch) {
  return mix64(mix64(seed) ^ static_cast<std::uint64_t>(epoch));
}

std::vector<PreparedSample> first_per_subset(const std::vector<PreparedSample>& samples, std::size_t limit) {
  if (limit == 0) return samples;
  std::map<std::string, std::size_t> taken;
  std::vector<PreparedSample> out;
  for (const PreparedSample& s : samples)
    if (taken[s.subset]++ < limit) out.push_back(s);
  return out;
}

Batch resized(const Batch& batch, ImageSize size) {
  const int64_t from = batch.images.size(3);
  if (size.width < 1 || size.height < 1) throw std::invalid_argument(fmt::format("resized: size {}", to_string(size)));
  const double scale = static_cast<double>(size.width) / static_cast<double>(from);
  if (std::abs(batch.images.size(2) * scale - size.height) > 1e-9)
    throw std::invalid_argument(
        fmt::format("resized: {}x{} images to {}, another shape", from, batch.images.size(2), to_string(size)));
  Batch out = batch;
  namespace F = torch::nn::functional;
  auto options = F::InterpolateFuncOptions().size(std::vector<int64_t>{size.height, size.width});
  if (size.width < from)
    options.mode(torch::kArea);
  else
    options.mode(torch::kBilinear).align_corners(false);
  out.images = F::interpolate(batch.images, options);
  for (std::vector<Grasp>& labels : out.labels)
    for (Grasp& g : labels) g.cx *= scale, g.cy *= scale, g.w *= scale, g.h *= scale;
  return out;
}

std::mt19937_64 sample_rng(std::uint64_t seed, int epoch, std::size_t index) {
  return std::mt19937_64(mix64(epoch_seed(seed, epoch) ^ mix64(static_cast<std::uint64_t>(index) + 1)));
}

AugmentSample load_sample(const PreparedSample& sample, const AugmentConfig* augment, std::mt19937_64& rng, int view) {
  AugmentSample s{read_image(sample.image_path), cv::Mat(), sample.grasps, sample.centre_offsets};
  if (!augment || view == 0) return s;
  if (view == kDrawnView) return augment_online(s, *augment, rng);
  return apply_transform(s, augment->steps.at(static_cast<std::size_t>(view - 1)).transform, rng, *augment);
}

// One epoch in flight: batch b is prepared by whichever worker takes it and handed out in order.
struct GraspBatches::State {
  int epoch = 0;
  std::vector<std::size_t> order;
  std::size_t total = 0;       // batches in the epoch
  std::size_t dispatched = 0;  // batches taken by a worker
  std::size_t consumed = 0;    // batches handed to the consumer
  bool stopping = false;
  std::map<std::size_t, Batch> ready;
  std::map<std::size_t, std::exception_ptr> failed;
  std::mutex mutex;
  std::condition_variable work_cv, ready_cv;
  std::vector<std::thread> workers;
};

GraspBatches::GraspBatches(std::vector<PreparedSample> samples, BatchOptions options)
    : samples_(std::move(samples)), options_(std::move(options)) {
  if (samples_.empty()) throw std::invalid_argument("batches: no samples");
  if (options_.batch_size < 1) throw std::invalid_argument("batches: the batch size must be at least 1");
  if (options_.workers < 1) throw std::invalid_argument("batches: at least one worker is needed");
  if (options_.shards < 1 || options_.shard < 0 || options_.shard >= options_.shards)
    throw std::invalid_argument("batches: shard " + std::to_string(options_.shard) + " of " +
                                std::to_string(options_.shards));
  if (options_.augment) validate(*options_.augment);
}

GraspBatches::~GraspBatches() { stop(); }

int GraspBatches::views() const {
  return options_.augment && options_.all_views ? 1 + static_cast<int>(options_.augment->steps.size()) : 1;
}

std::size_t GraspBatches::items() const { return samples_.size() * static_cast<std::size_t>(views()); }

std::size_t GraspBatches::batches() const {
  const auto b = static_cast<std::size_t>(options_.batch_size);
  return (items() + b - 1) / b;
}

std::vector<std::size_t> GraspBatches::epoch_order(int epoch) const {
  std::vector<std::size_t> order(items());
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (options_.shuffle) {
    // Fisher-Yates with split.h's portable bounded integer: the same order on every standard library.
    std::mt19937_64 rng(epoch_seed(options_.seed, epoch));
    for (std::size_t i = order.size(); i-- > 1;) std::swap(order[i], order[uniform_below(rng, i + 1)]);
  }
  return order;
}

Batch GraspBatches::build(std::size_t batch, int epoch, const std::vector<std::size_t>& order) const {
  const std::size_t first = batch * options_.batch_size;
  std::size_t begin = first, end = std::min(order.size(), first + options_.batch_size);
  Batch out;
  if (options_.shards > 1) {
    const std::size_t n = end - begin, shards = options_.shards, shard = options_.shard;
    const std::size_t base = n / shards, extra = n % shards;
    begin += shard * base + std::min(shard, extra);
    end = begin + base + (shard < extra ? 1 : 0);
    if (begin == end) {
      begin = first, end = first + 1;
      out.counted = false;
    }
  }
  const auto views = static_cast<std::size_t>(this->views());
  for (std::size_t i = begin; i < end; ++i) {
    const std::size_t item = order[i], index = item / views;
    const int view = views > 1 ? static_cast<int>(item % views) : kDrawnView;
    auto rng = sample_rng(options_.seed, epoch, item);
    AugmentSample s = load_sample(samples_[index], options_.augment ? &*options_.augment : nullptr, rng, view);
    if (!out.images.defined()) {
      out.images = torch::empty({static_cast<int64_t>(end - begin), 3, s.image.rows, s.image.cols});
    } else if (s.image.rows != out.images.size(2) || s.image.cols != out.images.size(3)) {
      throw std::runtime_error(fmt::format("{}: {}x{} image in a batch of {}x{} images", samples_[index].image_path,
                                           s.image.cols, s.image.rows, out.images.size(3), out.images.size(2)));
    }
    write_image_tensor(s.image, out.images[static_cast<int64_t>(i - begin)]);
    out.labels.push_back(std::move(s.grasps));
    out.centre_offsets.push_back(std::move(s.centre_offsets));
    out.indices.push_back(index);
    out.views.push_back(view);
  }
  return out;
}

void GraspBatches::start_epoch(int epoch) {
  stop();
  state_ = std::make_unique<State>();
  State& st = *state_;
  st.epoch = epoch;
  st.order = epoch_order(epoch);
  st.total = batches();
  const std::size_t ahead = static_cast<std::size_t>(std::max(options_.prefetch, options_.workers));
  for (int w = 0; w < options_.workers; ++w) {
    st.workers.emplace_back([this, &st, ahead] {
      for (;;) {
        std::size_t b;
        {
          std::unique_lock<std::mutex> lock(st.mutex);
          st.work_cv.wait(
              lock, [&] { return st.stopping || st.dispatched >= st.total || st.dispatched < st.consumed + ahead; });
          if (st.stopping || st.dispatched >= st.total) return;
          b = st.dispatched++;
        }
        std::optional<Batch> batch;
        std::exception_ptr error;
        try {
          batch = build(b, st.epoch, st.order);
        } catch (...) {
          error = std::current_exception();
        }
        {
          std::lock_guard<std::mutex> lock(st.mutex);
          if (error) {
            st.failed[b] = error;
          } else {
            st.ready[b] = std::move(*batch);
          }
        }
        st.ready_cv.notify_all();
      }
    });
  }
}

std::optional<Batch> GraspBatches::next() {
  if (!state_) throw std::logic_error("batches: next() before start_epoch()");
  State& st = *state_;
  std::unique_lock<std::mutex> lock(st.mutex);
  if (st.consumed >= st.total) return std::nullopt;
  const std::size_t b = st.consumed;
  st.ready_cv.wait(lock, [&] { return st.ready.count(b) > 0 || st.failed.count(b) > 0; });
  if (auto it = st.failed.find(b); it != st.failed.end()) std::rethrow_exception(it->second);
  Batch batch = std::move(st.ready.at(b));
  st.ready.erase(b);
  ++st.consumed;
  lock.unlock();
  st.work_cv.notify_all();
  return batch;
}

void GraspBatches::stop() {
  if (!state_) return;
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->stopping = true;
  }
  state_->work_cv.notify_all();
  for (auto& t : state_->workers) t.join();
  state_.reset();
}

}  // namespace ragrasp
