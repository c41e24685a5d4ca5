// The moving average of the weights (train.ema_decay): its rate, its update, and that it is a copy
// which training never reads.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "ragrasp/core/config.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/train/weight_average.h"

namespace ragrasp {
namespace {

ModelConfig slim_ragt() {
  ModelConfig m;
  m.name = "SLIM-RAGT/3";
  m.architecture = Architecture::kRagt3;
  m.input_size = square_input(64);
  m.head = head_defaults(Architecture::kRagt3);
  for (auto& [key, width] : m.head) width = 32;
  m.head["ffn_dim"] = 64;
  return m;
}

TEST(WeightAverage, DecayRampsUpToTheConfiguredValue) {
  EXPECT_DOUBLE_EQ(average_decay(0.999, 0), 0.1);
  EXPECT_DOUBLE_EQ(average_decay(0.999, 90), 0.91);
  EXPECT_DOUBLE_EQ(average_decay(0.999, 8990), 0.999);  // (1 + 8990) / (10 + 8990) = 0.999
  EXPECT_DOUBLE_EQ(average_decay(0.999, 1000000), 0.999);
  EXPECT_DOUBLE_EQ(average_decay(0.5, 0), 0.1);
  EXPECT_DOUBLE_EQ(average_decay(0.5, 100), 0.5);
}

TEST(WeightAverage, UpdateMixesEveryFloatTensorAndCopiesCounters) {
  torch::manual_seed(1);
  auto average = build_model(slim_ragt());
  auto current = build_model(slim_ragt());
  // Batch statistics that differ between the two, and a BatchNorm batch counter that moved.
  current->train();
  current->forward(torch::rand({2, 3, 64, 64}));
  std::vector<torch::Tensor> before;
  for (const auto& t : average->parameters()) before.push_back(t.detach().clone());
  for (const auto& t : average->buffers()) before.push_back(t.clone());
  std::vector<torch::Tensor> current_before;
  for (const auto& t : current->parameters()) current_before.push_back(t.detach().clone());

  // The parameters move in the optimiser's pass (none has a gradient here: only the average moves), the buffers
  // after it.
  torch::optim::AdamW optimizer(current->parameters());
  const AverageStep step = average_step(average, current, 0.999, 90);  // d = 0.91
  EXPECT_FLOAT_EQ(step.weight, 0.09f);
  update_parameters(optimizer, 1.0f, &step);
  update_averaged_buffers(average, current, 0.999, 90);
  const auto ap = average->parameters(), cp = current->parameters();
  const auto ab = average->buffers(), cb = current->buffers();
  ASSERT_EQ(before.size(), ap.size() + ab.size());
  double worst = 0;
  for (std::size_t i = 0; i < ap.size(); ++i)
    worst = std::max(worst, (ap[i] - (0.91 * before[i] + 0.09 * cp[i])).abs().max().item<double>());
  int counters = 0;
  for (std::size_t i = 0; i < ab.size(); ++i) {
    const torch::Tensor& old = before[ap.size() + i];
    if (ab[i].is_floating_point()) {
      worst = std::max(worst, (ab[i] - (0.91 * old + 0.09 * cb[i])).abs().max().item<double>());
    } else {
      EXPECT_TRUE(torch::equal(ab[i], cb[i]));
      EXPECT_FALSE(torch::equal(old, cb[i]));  // the counter really moved: 0 -> 1
      ++counters;
    }
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_GT(counters, 10);  // one per BatchNorm
  // The current weights are left alone: only the average moves.
  ASSERT_EQ(current_before.size(), cp.size());
  for (std::size_t i = 0; i < cp.size(); ++i) EXPECT_TRUE(torch::equal(cp[i], current_before[i])) << i;
}

TEST(WeightAverage, RefusesNetworksOfAnotherLayout) {
  auto slim = build_model(slim_ragt());
  ModelConfig wide = slim_ragt();
  wide.architecture = Architecture::kRara;
  wide.head = head_defaults(Architecture::kRara);
  auto other = build_model(wide);
  EXPECT_THROW(average_step(slim, other, 0.9, 0), std::invalid_argument);
  EXPECT_THROW(update_averaged_buffers(slim, other, 0.9, 0), std::invalid_argument);
}

}  // namespace
}  // namespace ragrasp
