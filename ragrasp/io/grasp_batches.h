#pragma once
// The data pipeline of training and evaluation: samples of a prepared split, in batches of model-ready
// image tensors [B, 3, H, W] (RGB, float in [0, 1]) and their labels (model-input pixels). Images are
// decoded, augmented online and converted on worker threads, a few batches ahead of the consumer.
//
// An epoch holds each sample once (augmented online by one drawn step), or, with `all_views`, each sample in
// every one of its views: as stored, then once per augmentation step (the authors' offline 8x set, online).
//
// The result does not depend on the number of workers or on thread timing: an epoch's order is drawn
// from (seed, epoch), and each item's augmentation from its own generator seeded from
// (seed, epoch, item index), so the same batches come out in the same order either way.
#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include "datasets/augment.h"
#include "datasets/prepare.h"

namespace ragrasp {

// The view of a sample that one augmentation step drawn online makes (an epoch of one view per sample).
inline constexpr int kDrawnView = -1;

struct Batch {
  torch::Tensor images;                             // [B, 3, H, W] float, CPU
  std::vector<std::vector<Grasp>> labels;           // per image, model-input pixels
  std::vector<std::vector<double>> centre_offsets;  // per image: one per label, or empty when the set has none
  std::vector<std::size_t> indices;                 // each image's index among the pipeline's samples
  std::vector<int> views;  // each image's view: kDrawnView, or with all views 0 as stored, v the v-th step's transform
  // False for a data-parallel rank whose share of a short last batch is empty: it holds a stand-in image (the
  // batch's first) so that the rank runs the step with the others, and its loss must count zero.
  bool counted = true;
};

struct BatchOptions {
  int batch_size = 8;
  bool shuffle = true;                   // a new seeded order every epoch; else the samples' order
  std::optional<AugmentConfig> augment;  // online augmentation (mode ignored); none: images as stored
  // With `augment`: every sample in all 1 + steps views each epoch (each step's transform applied, its
  // probability ignored), instead of one drawn view.
  bool all_views = false;
  std::uint64_t seed = 42;
  int workers = 1;   // threads that decode and augment
  int prefetch = 2;  // batches a worker may prepare ahead of the consumer
  // Data-parallel ranks: every batch of the epoch's order (batch_size samples, the global batch) is split into
  // `shards` contiguous parts, as even as can be, and this pipeline yields part `shard`. The order and each
  // sample's augmentation do not depend on the split, so any number of ranks sees the same samples.
  int shard = 0, shards = 1;
};

// The first `limit` samples of each subset, in their order (limit 0: all of them).
std::vector<PreparedSample> first_per_subset(const std::vector<PreparedSample>& samples, std::size_t limit);

// The batch at another input size of its shape: images resized (area averaging when smaller, bilinear when
// larger), each label's centre and size scaled by size / the batch's size; angles, and centre offsets (fractions of
// their object), as they are.
Batch resized(const Batch& batch, ImageSize size);

// A seed for everything random in one epoch (its order, torch's generator for dropout), from the run's seed.
std::uint64_t epoch_seed(std::uint64_t seed, int epoch);

// The generator of one sample's augmentation in one epoch.
std::mt19937_64 sample_rng(std::uint64_t seed, int epoch, std::size_t index);

// Decodes one sample's image (8-bit BGR) and labels, then, when `augment` is given, makes the view asked for:
// kDrawnView one step drawn online, 0 the image as stored, v > 0 the v-th step's transform.
AugmentSample load_sample(const PreparedSample& sample, const AugmentConfig* augment, std::mt19937_64& rng,
                          int view = kDrawnView);

class GraspBatches {
 public:
  // Throws std::invalid_argument on an empty sample list, a batch size or worker count below 1.
  GraspBatches(std::vector<PreparedSample> samples, BatchOptions options);
  ~GraspBatches();
  GraspBatches(const GraspBatches&) = delete;
  GraspBatches& operator=(const GraspBatches&) = delete;

  std::size_t samples() const { return samples_.size(); }
  int views() const;            // per sample and epoch
  std::size_t items() const;    // images per epoch: samples() * views()
  std::size_t batches() const;  // per epoch; the last batch may be smaller

  // The order of one epoch: a permutation of the items, item i being view i % views() of sample i / views().
  std::vector<std::size_t> epoch_order(int epoch) const;

  // Starts preparing the batches of an epoch (stopping any epoch still running).
  void start_epoch(int epoch);
  // The next batch of the current epoch, or nothing at its end. Rethrows a worker's error (an unreadable
  // image names its file).
  std::optional<Batch> next();

 private:
  struct State;
  Batch build(std::size_t batch, int epoch, const std::vector<std::size_t>& order) const;
  void stop();

  std::vector<PreparedSample> samples_;
  BatchOptions options_;
  std::unique_ptr<State> state_;
};

}  // namespace ragrasp
