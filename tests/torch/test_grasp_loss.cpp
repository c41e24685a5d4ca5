// Tests of the three-term grasp loss (docs/method.md §4) and its optional ranking term: hand-computed values, empty
// batches, label weights, gradients, and a random case against the formula written out directly.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <vector>

#include "ragrasp/ram/anchor_coder.h"
#include "ragrasp/ram/grasp_loss.h"

namespace ragrasp {
namespace {

double softplus(double x) { return std::log1p(std::exp(x)); }  // BCE-with-logits: target 1 -> sp(-x), 0 -> sp(x)

AnchorTargets empty_targets(int64_t n, int64_t k, int64_t g) {
  return {torch::zeros({n, k, g, g}, torch::kBool), torch::zeros({n, k, 5, g, g}), torch::zeros({n, k, g, g})};
}

// k = 2 on a 2 x 2 grid; raw channel a*6 + f. Positives: anchor 0 of cell (0, 0) and anchor 1 of cell (1, 1).
struct HandCase {
  torch::Tensor raw = torch::zeros({1, 12, 2, 2});
  AnchorTargets targets = empty_targets(1, 2, 2);
  HandCase() {
    targets.positive[0][0][0][0] = true;
    targets.positive[0][1][1][1] = true;
    targets.weight[0][0][0][0] = 1;
    targets.weight[0][1][1][1] = 1;
    raw[0][0][0][0] = 2;   // positive logit 2: BCE = ln(1 + e^-2) = 0.1269280110429725
    raw[0][6][1][1] = 0;   // positive logit 0: ln 2
    raw[0][0][0][1] = -1;  // negative logit -1: ln(1 + e^-1) = 0.31326168751822286
    raw[0][6][1][0] = 3;   // negative logit 3: ln(1 + e^3) = 3.048587351573742; the other 4 negatives: ln 2
    // Positive 1: predicted tx 0.5 against 0, ttheta 0 against 1: squared errors 0.25 + 1 = 1.25.
    raw[0][1][0][0] = 0.5;
    targets.offsets[0][0][4][0][0] = 1;
    // Positive 2: predicted tx 0 against 2: squared error 4.
    targets.offsets[0][1][0][1][1] = 2;
    // Offsets predicted on a negative anchor take no part.
    raw[0][3][0][1] = 7;
  }
};
// L1 = (0.1269280110429725 + ln 2) / 2; L2 = (0.31326168751822286 + 3.048587351573742 + 4 ln 2) / 6;
// L3 = (1.25 + 4) / (5 * 2).
constexpr double kL1 = 0.4100375958014589, kL2 = 1.0224062935552911, kL3 = 0.525;

TEST(GraspLoss, HandComputedTerms) {
  const HandCase c;
  const auto t = grasp_loss(c.raw, c.targets, LossWeights{2, 0.5, 10});
  EXPECT_NEAR(t.pos.item<double>(), kL1, 1e-6);
  EXPECT_NEAR(t.neg.item<double>(), kL2, 1e-6);
  EXPECT_NEAR(t.reg.item<double>(), kL3, 1e-6);
  EXPECT_NEAR(t.total.item<double>(), 6.581278338380564, 1e-5);  // 2 L1 + 0.5 L2 + 10 L3
  EXPECT_EQ(t.total.dim(), 0);
  // The Table 1 defaults: 2 L1 + 0.024 L2 + 10 L3.
  const auto d = grasp_loss(c.raw, c.targets, LossWeights{});
  EXPECT_NEAR(d.total.item<double>(), 2 * kL1 + 0.024 * kL2 + 10 * kL3, 1e-5);
}

TEST(GraspLoss, ZeroLogitsGiveLn2) {
  AnchorTargets t = empty_targets(2, 3, 4);
  t.positive[1][2][3][0] = true;
  t.weight[1][2][3][0] = 1;
  const auto l = grasp_loss(torch::zeros({2, 18, 4, 4}), t, LossWeights{1, 1, 1});
  EXPECT_NEAR(l.pos.item<double>(), std::log(2.0), 1e-6);
  EXPECT_NEAR(l.neg.item<double>(), std::log(2.0), 1e-6);
  EXPECT_EQ(l.reg.item<double>(), 0);
}

TEST(GraspLoss, HalfPrecisionIsSummedInFloat) {
  // A RARA-15 batch: 80 * 15 * 26 * 26 = 811,200 anchors, more than half precision can count (65,504).
  AnchorTargets t = empty_targets(80, 15, 26);
  t.positive[0][0][0][0] = true;
  t.weight[0][0][0][0] = 1;
  const auto l = grasp_loss(torch::zeros({80, 90, 26, 26}, torch::kHalf), t, LossWeights{});
  EXPECT_EQ(l.total.scalar_type(), torch::kFloat);
  EXPECT_NEAR(l.pos.item<double>(), std::log(2.0), 1e-6);
  EXPECT_NEAR(l.neg.item<double>(), std::log(2.0), 1e-6);
}

TEST(GraspLoss, NoPositivesGivesZeroNotNaN) {
  torch::manual_seed(1);
  const auto raw = torch::randn({2, 18, 4, 4}).requires_grad_();
  const auto t = empty_targets(2, 3, 4);
  const auto l = grasp_loss(raw, t, LossWeights{2, 0.024, 10});
  EXPECT_EQ(l.pos.item<double>(), 0);
  EXPECT_EQ(l.reg.item<double>(), 0);
  // L2 is the mean of ln(1 + e^x) over all 2*3*16 confidences.
  const double l2 =
      torch::nn::functional::softplus(raw.detach().unflatten(1, {3, 6}).select(2, 0)).mean().item<double>();
  EXPECT_NEAR(l.neg.item<double>(), l2, 1e-6);
  EXPECT_NEAR(l.total.item<double>(), 0.024 * l2, 1e-6);
  l.total.backward();
  EXPECT_TRUE(torch::isfinite(raw.grad()).all().item<bool>());
}

// A batch of no images: every term 0, for either assignment.
TEST(GraspLoss, EmptyBatchGivesZero) {
  for (const LabelAssignment assignment : {LabelAssignment::kLast, LabelAssignment::kNearest}) {
    AnchorConfig c;
    c.anchors = 3;
    c.assignment = assignment;
    const AnchorTargets t = encode_targets({}, c);
    const auto raw = torch::zeros({0, 18, t.positive.size(2), t.positive.size(3)}).requires_grad_();
    const auto l = grasp_loss(raw, t, LossWeights{2, 0.024, 10, 1});
    EXPECT_EQ(l.total.item<double>(), 0) << name_of(assignment);
    EXPECT_EQ(l.reg.item<double>(), 0) << name_of(assignment);
    l.total.backward();
    EXPECT_EQ(raw.grad().numel(), 0);
  }
}

TEST(GraspLoss, WeightsScaleTheRegressionAndSetTheConfidenceTarget) {
  HandCase c;
  c.targets.weight[0][0][0][0] = 0.5;  // positive 1, logit 2
  c.targets.weight[0][1][1][1] = 1;    // positive 2, logit 0
  const auto t = grasp_loss(c.raw, c.targets, LossWeights{2, 0.5, 10});
  EXPECT_NEAR(t.reg.item<double>(), 0.4625, 1e-6);  // (0.5 * 1.25 + 1 * 4) / 10: still divided by 5 per positive
  // BCE with target y is softplus(x) - y x: (softplus(2) - 0.5 * 2 + ln 2) / 2.
  EXPECT_NEAR(t.pos.item<double>(), (std::log1p(std::exp(2.0)) - 1 + std::log(2.0)) / 2, 1e-6);
  EXPECT_NEAR(t.neg.item<double>(), kL2, 1e-6);  // negatives keep target 0
}

TEST(GraspLoss, RegressionGradientsOnlyOnPositiveOffsets) {
  HandCase c;
  const auto raw = c.raw.clone().requires_grad_();
  grasp_loss(raw, c.targets, LossWeights{0, 0, 1}).total.backward();
  const auto g = raw.grad();
  // dL3/dp = 2 (p - t) / (5 * 2): 0.1 on positive 1's tx, -0.2 on its ttheta, -0.4 on positive 2's tx.
  EXPECT_NEAR(g[0][1][0][0].item<double>(), 0.1, 1e-6);
  EXPECT_NEAR(g[0][5][0][0].item<double>(), -0.2, 1e-6);
  EXPECT_NEAR(g[0][7][1][1].item<double>(), -0.4, 1e-6);
  EXPECT_EQ((g != 0).sum().item<int64_t>(), 3);
}

TEST(GraspLoss, ConfidenceGradientsOnTheConfidenceChannels) {
  HandCase c;
  auto raw = c.raw.clone().requires_grad_();
  grasp_loss(raw, c.targets, LossWeights{1, 0, 0}).total.backward();
  // dL1/dx = -sigmoid(-x) / 2 on the two positive logits: x = 2 -> -0.05960146101, x = 0 -> -0.25.
  EXPECT_NEAR(raw.grad()[0][0][0][0].item<double>(), -0.0596014610, 1e-6);
  EXPECT_NEAR(raw.grad()[0][6][1][1].item<double>(), -0.25, 1e-6);
  EXPECT_EQ((raw.grad() != 0).sum().item<int64_t>(), 2);

  raw = c.raw.clone().requires_grad_();
  grasp_loss(raw, c.targets, LossWeights{0, 1, 0}).total.backward();
  // Every negative confidence gets sigmoid(x) / 6, nothing else: 6 nonzero entries, all in channels 0 and 6.
  EXPECT_NEAR(raw.grad()[0][0][0][1].item<double>(), 1 / (1 + std::exp(1.0)) / 6, 1e-6);
  EXPECT_EQ((raw.grad() != 0).sum().item<int64_t>(), 6);
  const auto conf_channels = raw.grad().unflatten(1, {2, 6}).select(2, 0);
  EXPECT_EQ((conf_channels != 0).sum().item<int64_t>(), 6);
}

TEST(GraspLoss, RandomCaseMatchesTheFormula) {
  torch::manual_seed(11);
  const int64_t n = 2, k = 3, g = 4;
  const auto raw = torch::randn({n, 6 * k, g, g}) * 2;
  AnchorTargets t;
  t.positive = torch::rand({n, k, g, g}) < 0.3;
  t.offsets = torch::randn({n, k, 5, g, g}) * t.positive.unsqueeze(2);
  t.weight = (torch::rand({n, k, g, g}) * 0.5 + 0.5) * t.positive;  // weighted labels: in [0.5, 1]
  const auto l = grasp_loss(raw, t, LossWeights{2, 0.024, 10});

  const auto raw_d = raw.to(torch::kDouble), offsets_d = t.offsets.to(torch::kDouble);
  const auto weight_d = t.weight.to(torch::kDouble);
  const auto r = raw_d.accessor<double, 4>();
  const auto o = offsets_d.accessor<double, 5>();
  const auto w = weight_d.accessor<double, 4>();
  const auto p = t.positive.accessor<bool, 4>();
  double l1 = 0, l2 = 0, l3 = 0;
  int n_pos = 0, n_neg = 0;
  for (int64_t b = 0; b < n; ++b)
    for (int64_t a = 0; a < k; ++a)
      for (int64_t i = 0; i < g; ++i)
        for (int64_t j = 0; j < g; ++j) {
          const double x = r[b][a * 6][i][j];
          if (!p[b][a][i][j]) {
            l2 += softplus(x);
            ++n_neg;
            continue;
          }
          l1 += softplus(x) - w[b][a][i][j] * x;  // BCE with the label's weight as its target
          ++n_pos;
          for (int f = 0; f < 5; ++f) l3 += w[b][a][i][j] * std::pow(r[b][a * 6 + 1 + f][i][j] - o[b][a][f][i][j], 2);
        }
  ASSERT_GT(n_pos, 0);
  l1 /= n_pos;
  l2 /= n_neg;
  l3 /= 5.0 * n_pos;
  EXPECT_NEAR(l.pos.item<double>(), l1, 1e-5);
  EXPECT_NEAR(l.neg.item<double>(), l2, 1e-5);
  EXPECT_NEAR(l.reg.item<double>(), l3, 1e-5);
  EXPECT_NEAR(l.total.item<double>(), 2 * l1 + 0.024 * l2 + 10 * l3, 1e-4);
}

TEST(GraspLoss, PerfectPredictionOfEncodedLabels) {
  AnchorConfig c;
  c.anchors = 3;
  const auto t = encode_targets({{{100, 120, 90, 25, 0.4}, {300, 50, 70, 15, 2.5}}, {{10, 400, 60, 18, 1.2}}}, c);
  const auto conf = torch::where(t.positive, torch::full({}, 20.0f), torch::full({}, -20.0f)).unsqueeze(2);
  const auto raw = torch::cat({conf, t.offsets}, 2).flatten(1, 2);
  const auto l = grasp_loss(raw, t, LossWeights{});
  EXPECT_EQ(l.reg.item<double>(), 0);
  EXPECT_LT(l.pos.item<double>(), 1e-8);
  EXPECT_LT(l.neg.item<double>(), 1e-8);
}

TEST(GraspLoss, NearestAssignmentLearnsTheClosestLabel) {
  // k = 1 on a 1 x 2 grid: cell (0, 0) is positive with three slots, cell (0, 1) negative.
  AnchorTargets t{torch::zeros({1, 1, 1, 2}, torch::kBool), torch::zeros({1, 1, 5, 1, 2}), torch::zeros({1, 1, 1, 2})};
  t.positive[0][0][0][0] = true;
  t.weight[0][0][0][0] = 1;
  t.candidates = torch::zeros({1, 1, 3, 5, 1, 2});
  t.candidate_weight = torch::zeros({1, 1, 3, 1, 2});
  t.candidate_valid = torch::zeros({1, 1, 3, 1, 2}, torch::kBool);
  t.candidates[0][0][1].fill_(1);    // slot 0: all offsets 0 (weight 1); slot 1: all 1 (weight 0.5)
  t.candidates[0][0][2].fill_(0.8);  // slot 2 is empty: its exact match must not count
  t.candidate_weight[0][0][0][0][0] = 1;
  t.candidate_weight[0][0][1][0][0] = 0.5;
  t.candidate_valid[0][0][0][0][0] = true;
  t.candidate_valid[0][0][1][0][0] = true;
  // Predicted offsets 0.8 everywhere: 5 * 0.64 = 3.2 against slot 0, 5 * 0.04 = 0.2 against slot 1.
  auto raw = torch::full({1, 6, 1, 2}, 0.8f);
  raw.select(1, 0).zero_();
  raw.requires_grad_(true);
  const auto l = grasp_loss(raw, t, LossWeights{0, 0, 1});
  EXPECT_NEAR(l.reg.item<double>(), 0.2 * 0.5 / 5, 1e-7);
  l.total.backward();
  // d/do of 0.5 (o - 1)^2 / 5 at 0.8: -0.04 on each positive offset; nothing on the negative cell.
  const auto grad = raw.grad();
  for (int f = 1; f < 6; ++f) {
    EXPECT_NEAR(grad[0][f][0][0].item<double>(), -0.04, 1e-7);
    EXPECT_EQ(grad[0][f][0][1].item<double>(), 0);
  }
  // Predicted offsets 0.2: slot 0 is the nearer, with weight 1.
  const auto near_zero = torch::full({1, 6, 1, 2}, 0.2f);
  EXPECT_NEAR(grasp_loss(near_zero, t, LossWeights{0, 0, 1}).reg.item<double>(), 5 * 0.04 / 5, 1e-7);
}

TEST(GraspLoss, NearestAssignmentOfEncodedLabelsIsZeroOnAnyOfThem) {
  AnchorConfig c;
  c.anchors = 3;
  c.assignment = LabelAssignment::kNearest;
  // Two grasps on one anchor (cell (2, 2), bin 0): a prediction of either costs nothing.
  const std::vector<Grasp> labels{{70, 70, 90, 25, 0.2}, {80, 75, 60, 15, 0.5}};
  const auto t = encode_targets({labels}, c);
  ASSERT_EQ(t.candidates.size(2), 2);
  const auto conf = torch::where(t.positive, torch::full({}, 20.0f), torch::full({}, -20.0f)).unsqueeze(2);
  for (int64_t slot = 0; slot < 2; ++slot) {
    const auto raw = torch::cat({conf, t.candidates.select(2, slot)}, 2).flatten(1, 2);
    EXPECT_EQ(grasp_loss(raw, t, LossWeights{}).reg.item<double>(), 0) << "slot " << slot;
  }
  // Halfway between them costs a quarter of the squared distance of the two, over 5.
  const auto mid = (t.candidates.select(2, 0) + t.candidates.select(2, 1)) / 2;
  const auto gap = (t.candidates.select(2, 0) - t.candidates.select(2, 1)).square().sum().item<double>();
  const auto raw = torch::cat({conf, mid}, 2).flatten(1, 2);
  EXPECT_NEAR(grasp_loss(raw, t, LossWeights{}).reg.item<double>(), gap / 4 / 5, 1e-5);
}

// The ranking term on HandCase: its 8 logits are 2 (positive), -1, 0, 0, 0, 0, 3, 0 (positive), so
// L4 = ln((e^2 + e^-1 + 5 + e^3) / (e^2 + 1)).
constexpr double kL4 = 1.3647945588707562;

TEST(GraspLoss, RankingTermHandComputed) {
  const HandCase c;
  EXPECT_EQ(grasp_loss(c.raw, c.targets, LossWeights{}).rank.item<double>(), 0);  // off by default
  const auto t = grasp_loss(c.raw, c.targets, LossWeights{2, 0.5, 10, 0.25});
  EXPECT_NEAR(t.rank.item<double>(), kL4, 1e-6);
  EXPECT_NEAR(t.total.item<double>(), 6.581278338380564 + 0.25 * kL4, 1e-5);
  EXPECT_NEAR(t.pos.item<double>(), kL1, 1e-6);  // the other terms are untouched
}

TEST(GraspLoss, RankingGradientIsTheSoftmaxShare) {
  HandCase c;
  const auto raw = c.raw.clone().requires_grad_();
  grasp_loss(raw, c.targets, LossWeights{0, 0, 0, 1}).total.backward();
  const auto g = raw.grad();
  // A negative gets its share of the image's softmax: e^3 / (e^2 + e^-1 + 5 + e^3) for the logit-3 one; a
  // positive its share of all minus its share of the positives: e^2 / 32.84 - e^2 / (e^2 + 1).
  EXPECT_NEAR(g[0][6][1][0].item<double>(), 0.6115720107747254, 1e-6);
  EXPECT_NEAR(g[0][0][0][0].item<double>(), -0.6558123084179811, 1e-6);
  EXPECT_NEAR(g.sum().item<double>(), 0, 1e-6);  // raising every logit alike changes nothing
  EXPECT_EQ((g.unflatten(1, {2, 6}).narrow(2, 1, 5) != 0).sum().item<int64_t>(), 0);  // no offset gradients
}

TEST(GraspLoss, RankingTermSkipsImagesWithoutPositivesAndSplitsLikeOneBatch) {
  torch::manual_seed(5);
  const auto raw = (torch::randn({3, 18, 4, 4}) * 3).requires_grad_();
  AnchorTargets t = empty_targets(3, 3, 4);
  t.positive[0][1][2][3] = true, t.positive[0][0][0][0] = true, t.positive[2][2][1][1] = true;  // image 1: none
  t.weight.copy_(t.positive);
  const LossWeights rank_only{0, 0, 0, 1};
  const auto whole = grasp_loss(raw, t, rank_only);
  // By hand: the mean over images 0 and 2 of logsumexp(all) - logsumexp(positives).
  const auto c = raw.detach().to(torch::kDouble).unflatten(1, {3, 6}).select(2, 0).flatten(1);
  const auto p = t.positive.flatten(1);
  double expected = 0;
  for (const int64_t b : {0, 2})
    expected += (c[b].logsumexp(0) - c[b].masked_select(p[b]).logsumexp(0)).item<double>() / 2;
  EXPECT_NEAR(whole.rank.item<double>(), expected, 1e-5);
  whole.total.backward();
  EXPECT_TRUE(torch::isfinite(raw.grad()).all().item<bool>());
  EXPECT_EQ((raw.grad()[1] != 0).sum().item<int64_t>(), 0);  // the image without positives gets nothing
  // Data-parallel ranks divide by the global batch's images with a positive: halves add up to the whole.
  const LossCounts counts = loss_counts(t);
  EXPECT_EQ(counts.ranked_images, 2);
  const auto part = [&](int64_t from, int64_t n) {
    const AnchorTargets s{t.positive.narrow(0, from, n), t.offsets.narrow(0, from, n), t.weight.narrow(0, from, n)};
    return grasp_loss(raw.detach().narrow(0, from, n), s, rank_only, &counts).rank.item<double>();
  };
  EXPECT_NEAR(part(0, 2) + part(2, 1), whole.rank.item<double>(), 1e-5);
}

TEST(GraspLoss, MismatchedShapesThrow) {
  const auto t = empty_targets(1, 3, 4);
  EXPECT_THROW(grasp_loss(torch::zeros({1, 12, 4, 4}), t, LossWeights{}), c10::Error);
  EXPECT_THROW(grasp_loss(torch::zeros({2, 18, 4, 4}), t, LossWeights{}), c10::Error);
  EXPECT_THROW(grasp_loss(torch::zeros({1, 18, 4, 5}), t, LossWeights{}), c10::Error);
}

}  // namespace
}  // namespace ragrasp
