// The training data pipeline: every sample once per epoch, the same batches whatever the worker count,
// images and labels as the augmentation makes them.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <stdexcept>

#include <opencv2/core.hpp>

#include "ragrasp/core/files.h"
#include "ragrasp/io/grasp_batches.h"
#include "ragrasp/io/image_tensor.h"
#include "tiny_training_set.h"

namespace ragrasp {
namespace {

std::vector<PreparedSample> training_samples() { return load_prepared(testing::TinyTrainingSet::get().prepared).train; }

BatchOptions augmented(int workers, int batch_size = 3) {
  BatchOptions o;
  o.batch_size = batch_size;
  o.seed = 11;
  o.workers = workers;
  o.augment = AugmentConfig{AugmentMode::online};
  return o;
}

std::vector<Batch> epoch(GraspBatches& batches, int e) {
  std::vector<Batch> out;
  batches.start_epoch(e);
  while (auto b = batches.next()) out.push_back(std::move(*b));
  return out;
}

// Each sample's views over an epoch's batches, sorted.
std::map<std::size_t, std::vector<int>> views_by_sample(const std::vector<Batch>& batches) {
  std::map<std::size_t, std::vector<int>> views;
  for (const Batch& b : batches)
    for (std::size_t j = 0; j < b.indices.size(); ++j) views[b.indices[j]].push_back(b.views.at(j));
  for (auto& [index, v] : views) std::sort(v.begin(), v.end());
  return views;
}

bool same_labels(const std::vector<Grasp>& a, const std::vector<Grasp>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].cx != b[i].cx || a[i].cy != b[i].cy || a[i].w != b[i].w || a[i].h != b[i].h || a[i].theta != b[i].theta)
      return false;
  return true;
}

TEST(GraspBatches, EverySampleOncePerEpochInShuffledBatches) {
  const auto samples = training_samples();
  ASSERT_EQ(samples.size(), 8u);
  GraspBatches batches(samples, augmented(2));
  EXPECT_EQ(batches.batches(), 3u);
  std::vector<std::vector<std::size_t>> orders;
  for (int e = 1; e <= 3; ++e) {
    std::vector<std::size_t> seen;
    const auto got = epoch(batches, e);
    ASSERT_EQ(got.size(), 3u);
    for (const Batch& b : got) {
      EXPECT_EQ(b.images.size(0), static_cast<int64_t>(b.indices.size()));
      EXPECT_EQ(b.labels.size(), b.indices.size());
      EXPECT_EQ(b.images.sizes().slice(1).vec(), (std::vector<int64_t>{3, testing::kTinyInput, testing::kTinyInput}));
      seen.insert(seen.end(), b.indices.begin(), b.indices.end());
    }
    EXPECT_EQ(got.back().indices.size(), 2u);  // 8 = 3 + 3 + 2
    EXPECT_EQ(seen, batches.epoch_order(e));
    std::vector<std::size_t> sorted = seen;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(sorted[i], i);
    orders.push_back(seen);
  }
  EXPECT_TRUE(orders[0] != orders[1] || orders[1] != orders[2]) << "the order should change between epochs";
}

TEST(GraspBatches, SameBatchesWhateverTheWorkerCount) {
  const auto samples = training_samples();
  GraspBatches one(samples, augmented(1)), three(samples, augmented(3));
  for (int e : {1, 2}) {
    const auto a = epoch(one, e), b = epoch(three, e);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].indices, b[i].indices);
      EXPECT_TRUE(torch::equal(a[i].images, b[i].images)) << "epoch " << e << " batch " << i;
      for (std::size_t j = 0; j < a[i].labels.size(); ++j) EXPECT_TRUE(same_labels(a[i].labels[j], b[i].labels[j]));
    }
  }
}

TEST(GraspBatches, ImagesAndLabelsAreTheSamplesAugmentation) {
  const auto samples = training_samples();
  const BatchOptions options = augmented(2);
  GraspBatches batches(samples, options);
  int changed = 0;
  for (const Batch& b : epoch(batches, 4)) {
    for (std::size_t j = 0; j < b.indices.size(); ++j) {
      const PreparedSample& s = samples[b.indices[j]];
      EXPECT_EQ(b.views[j], kDrawnView) << s.stem;
      auto rng = sample_rng(options.seed, 4, b.indices[j]);
      const AugmentSample expected =
          augment_online({read_image(s.image_path), cv::Mat(), s.grasps}, *options.augment, rng);
      EXPECT_TRUE(torch::equal(b.images[static_cast<int64_t>(j)], image_to_tensor(expected.image))) << s.stem;
      EXPECT_TRUE(same_labels(b.labels[j], expected.grasps)) << s.stem;
      changed += !same_labels(b.labels[j], s.grasps) ||
                 !torch::equal(b.images[static_cast<int64_t>(j)], image_to_tensor(read_image(s.image_path)));
    }
  }
  EXPECT_GT(changed, 0) << "online augmentation should change some samples";
}

// epoch_views: all: the authors' offline 8x set, online. Every sample appears 8 times an epoch, once in each
// view: as stored, then each of the 7 transforms, with the images and labels that transform makes.
TEST(GraspBatches, AllViewsListEverySampleInEachOfItsEightViews) {
  const auto samples = training_samples();
  BatchOptions options = augmented(2, 5);
  options.all_views = true;
  GraspBatches batches(samples, options);
  ASSERT_EQ(batches.views(), 8);
  EXPECT_EQ(batches.items(), 8 * samples.size());
  EXPECT_EQ(batches.batches(), (8 * samples.size() + 4) / 5);
  const std::vector<Batch> all = epoch(batches, 2);
  for (const Batch& b : all) {
    ASSERT_EQ(b.views.size(), b.indices.size());
    for (std::size_t j = 0; j < b.indices.size(); ++j) {
      const PreparedSample& s = samples[b.indices[j]];
      const int view = b.views[j];
      const cv::Mat stored = read_image(s.image_path);
      const auto image = b.images[static_cast<int64_t>(j)];
      if (view == 0) {
        EXPECT_TRUE(torch::equal(image, image_to_tensor(stored))) << s.stem;
        EXPECT_TRUE(same_labels(b.labels[j], s.grasps)) << s.stem;
        continue;
      }
      const Transform t = options.augment->steps[static_cast<std::size_t>(view - 1)].transform;
      std::vector<Grasp> moved;
      for (const Grasp& g : s.grasps) moved.push_back(transform_grasp(g, t, ImageSize{stored.cols, stored.rows}));
      EXPECT_TRUE(same_labels(b.labels[j], moved)) << s.stem << " " << name_of(t);
      if (t == Transform::rot90) {
        cv::Mat rotated;
        cv::rotate(stored, rotated, cv::ROTATE_90_CLOCKWISE);
        EXPECT_TRUE(torch::equal(image, image_to_tensor(rotated))) << s.stem;
      }
      if (!is_geometric(t)) EXPECT_FALSE(torch::equal(image, image_to_tensor(stored))) << s.stem << " " << name_of(t);
    }
  }
  const auto views_of = views_by_sample(all);
  ASSERT_EQ(views_of.size(), samples.size());
  for (const auto& [index, views] : views_of)
    EXPECT_EQ(views, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7})) << samples[index].stem;
  // One view per sample otherwise.
  GraspBatches one(samples, augmented(2, 5));
  EXPECT_EQ(one.views(), 1);
  EXPECT_EQ(one.items(), samples.size());
}

// train.transforms lists fewer: all views are then the image as it is and those, in their order.
TEST(GraspBatches, AllViewsOfFewerTransformsAreTheImageAndThose) {
  const auto samples = training_samples();
  BatchOptions options = augmented(2, 4);
  options.augment = online_augmentation({Transform::rot180, Transform::vflip});
  options.all_views = true;
  GraspBatches batches(samples, options);
  ASSERT_EQ(batches.views(), 3);
  EXPECT_EQ(batches.items(), 3 * samples.size());
  const std::vector<Batch> all = epoch(batches, 1);
  for (const Batch& b : all)
    for (std::size_t j = 0; j < b.indices.size(); ++j) {
      const PreparedSample& s = samples[b.indices[j]];
      if (b.views.at(j) != 2) continue;
      const cv::Mat stored = read_image(s.image_path);
      cv::Mat flipped;
      cv::flip(stored, flipped, 0);
      EXPECT_TRUE(torch::equal(b.images[static_cast<int64_t>(j)], image_to_tensor(flipped))) << s.stem;
    }
  const auto views_of = views_by_sample(all);
  ASSERT_EQ(views_of.size(), samples.size());
  for (const auto& [index, views] : views_of) EXPECT_EQ(views, (std::vector<int>{0, 1, 2})) << samples[index].stem;
}

// A batch at another size (train.progressive): each smaller pixel the mean of the block it covers, the labels'
// centres and sizes scaled, angles, centre offsets and the rest as they were; the batch itself unchanged.
TEST(GraspBatches, ResizedBatchAveragesPixelsAndScalesLabels) {
  Batch b;
  b.images = torch::arange(2 * 3 * 4 * 4, torch::kFloat).reshape({2, 3, 4, 4});
  b.labels = {{Grasp{2, 1, 3, 1, 0.5}}, {Grasp{4, 4, 2, 2, 3.0}, Grasp{0, 0, 1, 1, 0}}};
  b.centre_offsets = {{0.25}, {0.0, 1.0}};
  b.indices = {7, 8};
  b.views = {kDrawnView, kDrawnView};
  const Batch half = resized(b, square_input(2));
  ASSERT_EQ(half.images.sizes(), (std::vector<int64_t>{2, 3, 2, 2}));
  EXPECT_FLOAT_EQ(half.images[0][0][0][0].item<float>(), 2.5f);   // (0 + 1 + 4 + 5) / 4
  EXPECT_FLOAT_EQ(half.images[1][2][1][1].item<float>(), 92.5f);  // 80 + (10 + 11 + 14 + 15) / 4
  ASSERT_EQ(half.labels.size(), 2u);
  EXPECT_TRUE(same_labels(half.labels[0], {Grasp{1, 0.5, 1.5, 0.5, 0.5}}));
  EXPECT_TRUE(same_labels(half.labels[1], {Grasp{2, 2, 1, 1, 3.0}, Grasp{0, 0, 0.5, 0.5, 0}}));
  EXPECT_EQ(half.centre_offsets, b.centre_offsets);
  EXPECT_EQ(half.indices, b.indices);
  EXPECT_EQ(half.views, b.views);
  EXPECT_DOUBLE_EQ(b.labels[0][0].cx, 2.0);
  EXPECT_EQ(b.images.size(3), 4);
  const Batch twice = resized(b, square_input(8));
  ASSERT_EQ(twice.images.sizes(), (std::vector<int64_t>{2, 3, 8, 8}));
  EXPECT_DOUBLE_EQ(twice.labels[1][0].cy, 8.0);
  EXPECT_NEAR(twice.images.mean().item<double>(), b.images.mean().item<double>(), 1e-3);
  EXPECT_THROW(resized(b, square_input(0)), std::invalid_argument);
}

TEST(GraspBatches, WithoutAugmentationInOrderAsStored) {
  const auto samples = training_samples();
  BatchOptions options;
  options.batch_size = 5;
  options.shuffle = false;
  GraspBatches batches(samples, options);
  const auto got = epoch(batches, 1);
  ASSERT_EQ(got.size(), 2u);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Batch& b = got[i / 5];
    EXPECT_EQ(b.indices[i % 5], i);
    EXPECT_TRUE(
        torch::equal(b.images[static_cast<int64_t>(i % 5)], image_to_tensor(read_image(samples[i].image_path))));
    EXPECT_TRUE(same_labels(b.labels[i % 5], samples[i].grasps));
  }
}

TEST(GraspBatches, AnUnreadableImageIsNamed) {
  auto samples = training_samples();
  samples[1].image_path = testing::TinyTrainingSet::get().root + "/missing.png";
  BatchOptions options;
  options.batch_size = 2;
  options.shuffle = false;
  GraspBatches batches(samples, options);
  batches.start_epoch(1);
  try {
    batches.next();
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.png"), std::string::npos) << e.what();
  }
}

TEST(GraspBatches, FirstPerSubsetKeepsEachSubsetsShare) {
  const auto samples = training_samples();
  const auto limited = first_per_subset(samples, 3);
  ASSERT_EQ(limited.size(), 6u);
  std::map<std::string, int> count;
  for (const auto& s : limited) ++count[s.subset];
  for (const auto& [subset, n] : count) EXPECT_EQ(n, 3) << subset;
  EXPECT_EQ(first_per_subset(samples, 0).size(), samples.size());
}

}  // namespace
}  // namespace ragrasp
