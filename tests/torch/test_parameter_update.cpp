// The one-pass end of a training step (ragrasp/train/parameter_update.h) against LibTorch's clip_grad_norm_,
// AdamW::step and lerp_ run one after another: the same bits for the parameters, both moments and the average,
// on the one-pass kernel (dense float32 parameters on a CPU with AVX2 and FMA) and on the operator path (a
// parameter whose gradient is laid out otherwise), and optimiser records that LibTorch's own step continues.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "ragrasp/train/parameter_update.h"

namespace ragrasp {
namespace {

struct Parameters {
  std::vector<torch::Tensor> net, average;
};

// A channels-last convolution weight, a long vector (split over the threads, with a remainder), a strided matrix
// (not dense: its gradient is contiguous), and one that never gets a gradient.
Parameters parameters() {
  torch::manual_seed(7);
  Parameters out;
  out.net.push_back(torch::randn({8, 5, 3, 3}).contiguous(torch::MemoryFormat::ChannelsLast));
  out.net.push_back(torch::randn({100003}));
  out.net.push_back(torch::randn({6, 14}).slice(1, 0, 14, 2));
  out.net.push_back(torch::randn({5}));
  for (auto& p : out.net) {
    out.average.push_back(p.detach().clone() + 0.1);
    p.requires_grad_(true);
  }
  return out;
}

Parameters copy(const Parameters& from) {
  Parameters out;
  for (const auto& p : from.net) out.net.push_back(p.detach().clone().requires_grad_(true));
  for (const auto& a : from.average) out.average.push_back(a.clone());
  // The strided matrix stays strided.
  out.net[2] = torch::empty_strided(from.net[2].sizes(), from.net[2].strides()).copy_(from.net[2].detach());
  out.net[2].requires_grad_(true);
  return out;
}

torch::optim::AdamWOptions options() { return torch::optim::AdamWOptions(3e-3).betas({0.9, 0.99}).weight_decay(0.01); }

void set_gradients(std::vector<torch::Tensor>& net, int step) {
  torch::manual_seed(100 + step);
  for (std::size_t i = 0; i + 1 < net.size(); ++i)
    net[i].mutable_grad() = torch::randn_like(net[i], torch::MemoryFormat::Preserve) * (step + 1);
}

void expect_same_bits(const torch::Tensor& a, const torch::Tensor& b, const std::string& what) {
  ASSERT_EQ(a.sizes(), b.sizes()) << what;
  EXPECT_TRUE(torch::equal(a, b)) << what << ": largest difference " << (a - b).abs().max().item<double>();
}

TEST(ParameterUpdate, OnePassComputesClippingAdamWAndTheAverageToTheBit) {
  const Parameters start = parameters();
  Parameters mine = copy(start), theirs = copy(start);
  ASSERT_FALSE(mine.net[2].is_non_overlapping_and_dense());
  torch::optim::AdamW my_optimizer(mine.net, options()), their_optimizer(theirs.net, options());
  // Clipping that bites (max norm 5 against gradients of norm 300 and more) and that does not (1e9); average
  // weights on both sides of lerp's 0.5, where its rounding changes form.
  const std::vector<double> max_norms = {5.0, 1e9, 5.0, 1e9, 5.0};
  const std::vector<float> weights = {0.9f, 0.6f, 0.5f, 0.002f, 0.25f};
  for (int step = 0; step < 5; ++step) {
    for (auto* optimizer : {&my_optimizer, &their_optimizer})
      for (auto& group : optimizer->param_groups())
        static_cast<torch::optim::AdamWOptions&>(group.options()).lr(3e-3 / (step + 1));
    set_gradients(mine.net, step);
    set_gradients(theirs.net, step);

    const float scale = clip_factor(mine.net, max_norms[step]);
    const AverageStep average{mine.average, weights[step]};
    update_parameters(my_optimizer, scale, &average);

    torch::nn::utils::clip_grad_norm_(theirs.net, max_norms[step]);
    their_optimizer.step();
    {
      torch::NoGradGuard no_grad;
      for (std::size_t i = 0; i < theirs.net.size(); ++i) theirs.average[i].lerp_(theirs.net[i], weights[step]);
    }
    if (max_norms[step] < 10)
      EXPECT_LT(scale, 0.05f);
    else
      EXPECT_EQ(scale, 1.0f);
  }
  for (std::size_t i = 0; i < start.net.size(); ++i) {
    const std::string which = "parameter " + std::to_string(i);
    expect_same_bits(mine.net[i], theirs.net[i], which);
    expect_same_bits(mine.average[i], theirs.average[i], which + "'s average");
    if (i + 1 < start.net.size()) EXPECT_FALSE(torch::equal(mine.net[i], start.net[i])) << which << " never moved";
    EXPECT_FALSE(torch::equal(mine.average[i], start.average[i])) << which << "'s average never moved";
  }
  EXPECT_TRUE(torch::equal(mine.net.back(), start.net.back()));  // no gradient: no update, no weight decay
  // The optimiser's records are LibTorch's own: its step carries on from them as from its own.
  ASSERT_EQ(my_optimizer.state().size(), 3u);
  set_gradients(mine.net, 5);
  set_gradients(theirs.net, 5);
  my_optimizer.step();
  their_optimizer.step();
  for (std::size_t i = 0; i < start.net.size(); ++i) {
    expect_same_bits(mine.net[i], theirs.net[i], "parameter " + std::to_string(i) + " after LibTorch's step");
    const std::string key = c10::guts::to_string(mine.net[i].unsafeGetTensorImpl());
    if (i + 1 == start.net.size()) {
      EXPECT_EQ(my_optimizer.state().count(key), 0u);
      continue;
    }
    const auto& state = static_cast<torch::optim::AdamWParamState&>(*my_optimizer.state().at(key));
    const auto& their_state = static_cast<torch::optim::AdamWParamState&>(
        *their_optimizer.state().at(c10::guts::to_string(theirs.net[i].unsafeGetTensorImpl())));
    EXPECT_EQ(state.step(), 6);
    expect_same_bits(state.exp_avg(), their_state.exp_avg(), "the first moment");
    expect_same_bits(state.exp_avg_sq(), their_state.exp_avg_sq(), "the second moment");
    EXPECT_EQ(state.exp_avg().strides(), their_state.exp_avg().strides());
  }
}

TEST(ParameterUpdate, WithoutAnAverageOrClippingItIsAdamWsStep) {
  const Parameters start = parameters();
  Parameters mine = copy(start), theirs = copy(start);
  torch::optim::AdamW my_optimizer(mine.net, options()), their_optimizer(theirs.net, options());
  for (int step = 0; step < 2; ++step) {
    set_gradients(mine.net, step);
    set_gradients(theirs.net, step);
    update_parameters(my_optimizer, 1.0f, nullptr);
    their_optimizer.step();
  }
  for (std::size_t i = 0; i < start.net.size(); ++i)
    expect_same_bits(mine.net[i], theirs.net[i], "parameter " + std::to_string(i));
  EXPECT_FALSE(torch::equal(mine.net[0], start.net[0]));
}

TEST(ParameterUpdate, TheClippingFactorIsTheOneClipGradNormScalesBy) {
  Parameters mine = parameters();
  set_gradients(mine.net, 0);
  std::vector<torch::Tensor> before;
  for (std::size_t i = 0; i + 1 < mine.net.size(); ++i) before.push_back(mine.net[i].grad().clone());
  const float factor = clip_factor(mine.net, 2.0);
  EXPECT_GT(factor, 0.0f);
  EXPECT_LT(factor, 1.0f);
  torch::nn::utils::clip_grad_norm_(mine.net, 2.0);
  for (std::size_t i = 0; i < before.size(); ++i) expect_same_bits(mine.net[i].grad(), before[i] * factor, "gradient");
  // Without gradients, and with a norm under the limit: nothing to scale.
  EXPECT_EQ(clip_factor(parameters().net, 2.0), 1.0f);
  EXPECT_EQ(clip_factor(mine.net, 1e9), 1.0f);
}

TEST(ParameterUpdate, RefusesAnAverageOfAnotherLayoutAndAmsgrad) {
  Parameters mine = parameters();
  set_gradients(mine.net, 0);
  torch::optim::AdamW optimizer(mine.net, options());
  const AverageStep shorter{{mine.average.begin(), mine.average.end() - 1}, 0.1f};
  EXPECT_THROW(update_parameters(optimizer, 1.0f, &shorter), std::invalid_argument);
  AverageStep reshaped{mine.average, 0.1f};
  reshaped.parameters[0] = reshaped.parameters[0].reshape({8, -1});
  EXPECT_THROW(update_parameters(optimizer, 1.0f, &reshaped), std::invalid_argument);
  torch::optim::AdamW amsgrad(mine.net, options().amsgrad(true));
  EXPECT_THROW(update_parameters(amsgrad, 1.0f, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace ragrasp
