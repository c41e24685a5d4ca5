// Tests of the Rotation Anchor Mechanism coder: matching, encoding, decoding and detection selection.
#include <gtest/gtest.h>
#include <torch/csrc/jit/api/function_impl.h>
#include <torch/csrc/jit/frontend/tracer.h>
#include <torch/torch.h>

#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {
namespace {

constexpr double kLnEps = -13.815510557964274;    // ln(1e-6): the logit target of a fraction 0
constexpr double kLnInvEps = 13.815510557935518;  // ln((1 - eps + eps) / eps): the capped fraction 1 - eps

double rad(double degrees) { return degrees * kPi / 180.0; }

AnchorConfig config_of(int anchors, int stride) {
  AnchorConfig c;
  c.anchors = anchors;
  c.stride = stride;
  return c;
}

// The only positive (a, i, j) of a one-image, one-label encoding.
std::tuple<int64_t, int64_t, int64_t> slot_of(const Grasp& g, const AnchorConfig& c) {
  const auto t = encode_targets({{g}}, c);
  const auto hits = t.positive.nonzero();
  EXPECT_EQ(hits.size(0), 1);
  return {hits[0][1].item<int64_t>(), hits[0][2].item<int64_t>(), hits[0][3].item<int64_t>()};
}

int64_t anchor_of(double degrees, int anchors) {
  return std::get<0>(slot_of({100, 100, 80, 20, rad(degrees)}, config_of(anchors, 32)));
}

// A raw head output that predicts the targets exactly: confidence logit +20 on positives, -20 elsewhere.
torch::Tensor perfect_raw(const AnchorTargets& t) {
  const auto conf = torch::where(t.positive, torch::full({}, 20.0f), torch::full({}, -20.0f)).unsqueeze(2);
  return torch::cat({conf, t.offsets}, 2).flatten(1, 2);  // [N, k*6, Hg, Wg], channel a*6 + f
}

TEST(AnchorCoder, BinEdgesThreeAnchors) {
  // theta_m = 60: bins [0, 60), [60, 120), [120, 180).
  EXPECT_EQ(anchor_of(0, 3), 0);
  EXPECT_EQ(anchor_of(59.999, 3), 0);
  EXPECT_EQ(anchor_of(60, 3), 1);  // pi/3 converts to 59.99999999999999: on the edge within 1e-9
  EXPECT_EQ(anchor_of(119.999, 3), 1);
  EXPECT_EQ(anchor_of(120, 3), 2);
  EXPECT_EQ(anchor_of(179.9, 3), 2);
}

TEST(AnchorCoder, BinEdgesOneAndFifteenAnchors) {
  for (double d : {0.0, 59.999, 60.0, 90.0, 179.9}) EXPECT_EQ(anchor_of(d, 1), 0) << d;
  // theta_m = 12.
  EXPECT_EQ(anchor_of(11.999, 15), 0);
  EXPECT_EQ(anchor_of(12, 15), 1);
  EXPECT_EQ(anchor_of(59.999, 15), 4);
  EXPECT_EQ(anchor_of(60, 15), 5);
  EXPECT_EQ(anchor_of(120, 15), 10);
  EXPECT_EQ(anchor_of(167.999, 15), 13);
  EXPECT_EQ(anchor_of(168, 15), 14);
  EXPECT_EQ(anchor_of(179.99, 15), 14);
}

TEST(AnchorCoder, AngleTargetOnAnEdgeAndInsideABin) {
  const auto c = config_of(3, 32);
  // 60 degrees: bin 1, btheta = 0, ttheta = ln(eps / 1).
  auto t = encode_targets({{{100, 100, 80, 20, rad(60)}}}, c);
  EXPECT_NEAR(t.offsets[0][1][4][3][3].item<double>(), kLnEps, 1e-5);
  // 75 degrees: bin 1, btheta = 0.25, ttheta = ln(0.250001 / 0.75) = -1.09860828867611.
  t = encode_targets({{{100, 100, 80, 20, rad(75)}}}, c);
  EXPECT_NEAR(t.offsets[0][1][4][3][3].item<double>(), -1.09860828867611, 1e-6);
}

TEST(AnchorCoder, CellEdges) {
  const Grasp base{100, 100, 80, 20, 0.3};
  auto cell = [&](double x, double y, int stride) {
    Grasp g = base;
    g.cx = x;
    g.cy = y;
    const auto [a, i, j] = slot_of(g, config_of(3, stride));
    return std::make_pair(i, j);
  };
  EXPECT_EQ(cell(31.999, 5, 32), std::make_pair(int64_t{0}, int64_t{0}));
  EXPECT_EQ(cell(32, 5, 32), std::make_pair(int64_t{0}, int64_t{1}));
  EXPECT_EQ(cell(5, 31.999, 32), std::make_pair(int64_t{0}, int64_t{0}));
  EXPECT_EQ(cell(5, 32, 32), std::make_pair(int64_t{1}, int64_t{0}));
  EXPECT_EQ(cell(0, 415.999, 32), std::make_pair(int64_t{12}, int64_t{0}));
  EXPECT_EQ(cell(15.999, 16, 16), std::make_pair(int64_t{1}, int64_t{0}));
  EXPECT_EQ(cell(16, 47.999, 16), std::make_pair(int64_t{2}, int64_t{1}));
  EXPECT_EQ(cell(31.999, 32, 16), std::make_pair(int64_t{2}, int64_t{1}));
  EXPECT_EQ(cell(32, 0, 16), std::make_pair(int64_t{0}, int64_t{2}));
}

TEST(AnchorCoder, OffsetValues) {
  AnchorConfig c = config_of(3, 32);
  // x = 40: j = 1, bx = 8/32 = 0.25, tx = -1.09860828867611; y = 32: i = 1, by = 0, ty = ln(eps).
  // w = 2 w_a: tw = ln(2 + eps) = 0.6931476805598203; h = h_a: th = ln(1 + eps) = 9.999995e-7.
  // 90 degrees: bin 1, btheta = 0.5, ttheta = ln(0.500001 / 0.5) = 1.999998e-6.
  const auto t = encode_targets({{{40, 32, 2 * c.anchor_w, c.anchor_h, rad(90)}}}, c);
  ASSERT_TRUE(t.positive[0][1][1][1].item<bool>());
  const auto o = t.offsets[0][1].select(1, 1).select(1, 1);
  EXPECT_NEAR(o[0].item<double>(), -1.09860828867611, 1e-6);
  EXPECT_NEAR(o[1].item<double>(), kLnEps, 1e-5);
  EXPECT_NEAR(o[2].item<double>(), 0.6931476805598203, 1e-6);
  EXPECT_NEAR(o[3].item<double>(), 9.999995e-7, 1e-9);
  EXPECT_NEAR(o[4].item<double>(), 1.999998e-6, 1e-9);
  EXPECT_EQ(t.weight[0][1][1][1].item<float>(), 1.0f);
  // Nothing else is set: one positive, its five (nonzero) offsets, one weight.
  EXPECT_EQ(t.positive.sum().item<int64_t>(), 1);
  EXPECT_EQ(t.weight.sum().item<float>(), 1.0f);
  EXPECT_EQ((t.offsets != 0).sum().item<int64_t>(), 5);
}

TEST(AnchorCoder, TargetShapes) {
  const auto t = encode_targets({{}, {}}, config_of(4, 16));
  EXPECT_EQ(t.positive.sizes(), (std::vector<int64_t>{2, 4, 26, 26}));
  EXPECT_EQ(t.offsets.sizes(), (std::vector<int64_t>{2, 4, 5, 26, 26}));
  EXPECT_EQ(t.weight.sizes(), (std::vector<int64_t>{2, 4, 26, 26}));
  EXPECT_EQ(t.positive.scalar_type(), torch::kBool);
  EXPECT_EQ(t.offsets.scalar_type(), torch::kFloat);
  EXPECT_EQ(t.positive.sum().item<int64_t>(), 0);
}

TEST(AnchorCoder, EdgesAreClampedIntoTheLastCellAndBin) {
  const auto c = config_of(3, 32);
  // x = y = 416 = input_size: cell (12, 12), fraction 1 capped to 1 - eps, tx = ty = ln(1 / eps).
  // theta just below pi converts to 179.99999999999997 degrees, on the 180 edge: bin 2, capped the same way.
  const auto t = encode_targets({{{416, 416, 80, 20, std::nextafter(kPi, 0.0)}}}, c);
  ASSERT_TRUE(t.positive[0][2][12][12].item<bool>());
  const auto o = t.offsets[0][2].select(1, 12).select(1, 12);
  EXPECT_NEAR(o[0].item<double>(), kLnInvEps, 1e-5);
  EXPECT_NEAR(o[1].item<double>(), kLnInvEps, 1e-5);
  EXPECT_NEAR(o[4].item<double>(), kLnInvEps, 1e-5);
  EXPECT_TRUE(torch::isfinite(t.offsets).all().item<bool>());
  // An angle outside [0, pi) is wrapped first: pi + pi/3 is 60 degrees, bin 1.
  EXPECT_EQ(std::get<0>(slot_of({100, 100, 80, 20, kPi + kPi / 3}, c)), 1);
}

TEST(AnchorCoder, LabelsOutsideTheInputAreSkipped) {
  const auto c = config_of(3, 32);
  const std::vector<Grasp> image{{-0.001, 100, 80, 20, 0.1}, {416.5, 100, 80, 20, 0.1}, {100, -1, 80, 20, 0.1},
                                 {100, 500, 80, 20, 0.1},    {NAN, 100, 80, 20, 0.1},   {200, 300, 80, 20, 0.1}};
  const auto t = encode_targets({image}, c);
  EXPECT_EQ(t.positive.sum().item<int64_t>(), 1);
  EXPECT_TRUE(t.positive[0][0][9][6].item<bool>());  // the last label: i = 300 / 32 = 9, j = 200 / 32 = 6
}

TEST(AnchorCoder, BadSizesThrow) {
  EXPECT_THROW(encode_targets({{{100, 100, -1, 20, 0.1}}}, config_of(3, 32)), c10::Error);
  EXPECT_THROW(encode_targets({{{100, 100, 80, 20, NAN}}}, config_of(3, 32)), c10::Error);
  const std::vector<std::vector<float>> too_few{{}};
  EXPECT_THROW(encode_targets({{{100, 100, 80, 20, 0.1}}}, config_of(3, 32), &too_few), c10::Error);
}

TEST(AnchorCoder, LastLabelOnASlotWins) {
  const auto c = config_of(3, 32);
  // Labels 0 and 2 share cell (3, 3) and bin 0; label 1 is in bin 1 of the same cell.
  const std::vector<Grasp> image{
      {100, 100, c.anchor_w, 20, rad(10)}, {101, 101, 80, 20, rad(70)}, {110, 105, 2 * c.anchor_w, 20, rad(20)}};
  const std::vector<std::vector<float>> weights{{0.5f, 0.25f, 3.0f}};
  const auto t = encode_targets({image}, c, &weights);
  EXPECT_EQ(t.positive.sum().item<int64_t>(), 2);
  ASSERT_TRUE(t.positive[0][0][3][3].item<bool>());
  ASSERT_TRUE(t.positive[0][1][3][3].item<bool>());
  // Label 2: bx = (110 - 96) / 32 = 0.4375, tw = ln(2 + eps); weight 3.
  const auto o = t.offsets[0][0].select(1, 3).select(1, 3);
  EXPECT_NEAR(o[0].item<double>(), std::log((0.4375 + 1e-6) / 0.5625), 1e-6);
  EXPECT_NEAR(o[2].item<double>(), 0.6931476805598203, 1e-6);
  EXPECT_EQ(t.weight[0][0][3][3].item<float>(), 3.0f);
  EXPECT_EQ(t.weight[0][1][3][3].item<float>(), 0.25f);
  // The same labels in the other order: label 0 now wins the shared slot.
  const std::vector<Grasp> reversed{image[2], image[1], image[0]};
  const auto r = encode_targets({reversed}, c);
  EXPECT_NEAR(r.offsets[0][0][2][3][3].item<double>(), 9.999995e-7, 1e-9);  // tw = ln(1 + eps)
  EXPECT_EQ(r.weight[0][0][3][3].item<float>(), 1.0f);
}

TEST(AnchorCoder, CentralLabelOnASlotWinsInEitherOrder) {
  auto c = config_of(3, 32);
  c.assignment = LabelAssignment::kCentral;
  // As above: labels 0 and 2 share cell (3, 3) and bin 0. Label 0 (bx = by = 0.125, btheta = 1/6) has
  // tx^2 + ty^2 + ttheta^2 = 10.16; label 2 (bx = 0.4375, by = 0.28125, btheta = 1/3) 1.42, so label 2 stays.
  const std::vector<Grasp> image{
      {100, 100, c.anchor_w, 20, rad(10)}, {101, 101, 80, 20, rad(70)}, {110, 105, 2 * c.anchor_w, 20, rad(20)}};
  const std::vector<Grasp> reversed{image[2], image[1], image[0]};
  const std::vector<std::vector<float>> weights{{0.5f, 0.25f, 3.0f}}, reversed_weights{{3.0f, 0.25f, 0.5f}};
  for (const auto& [labels, w] : {std::pair{image, weights}, std::pair{reversed, reversed_weights}}) {
    const auto t = encode_targets({labels}, c, &w);
    EXPECT_EQ(t.positive.sum().item<int64_t>(), 2);
    const auto o = t.offsets[0][0].select(1, 3).select(1, 3);
    EXPECT_NEAR(o[0].item<double>(), std::log((0.4375 + 1e-6) / 0.5625), 1e-6);
    EXPECT_NEAR(o[1].item<double>(), std::log((0.28125 + 1e-6) / 0.71875), 1e-6);
    EXPECT_NEAR(o[2].item<double>(), 0.6931476805598203, 1e-6);  // tw = ln(2 + eps)
    EXPECT_NEAR(o[4].item<double>(), std::log((1.0 / 3 + 1e-6) / (2.0 / 3)), 1e-6);
    EXPECT_EQ(t.weight[0][0][3][3].item<float>(), 3.0f);  // the kept label's weight
    EXPECT_EQ(t.weight[0][1][3][3].item<float>(), 0.25f);
  }
  // Equals: the first stays (the same grasp twice, the second twice as wide).
  const auto twins =
      encode_targets({{{100, 100, c.anchor_w, 20, rad(10)}, {100, 100, 2 * c.anchor_w, 20, rad(10)}}}, c);
  EXPECT_NEAR(twins.offsets[0][0][2][3][3].item<double>(), 9.999995e-7, 1e-9);  // tw = ln(1 + eps)
}

TEST(AnchorCoder, NearestAssignmentListsEveryLabelOfAnAnchor) {
  auto c = config_of(3, 32);
  c.assignment = LabelAssignment::kNearest;
  // As above: labels 0 and 2 share anchor 0 of cell (3, 3), label 1 has anchor 1 of it to itself.
  const std::vector<Grasp> image{
      {100, 100, c.anchor_w, 20, rad(10)}, {101, 101, 80, 20, rad(70)}, {110, 105, 2 * c.anchor_w, 20, rad(20)}};
  const std::vector<std::vector<float>> weights{{0.5f, 0.25f, 3.0f}};
  const auto t = encode_targets({image}, c, &weights);
  EXPECT_EQ(t.positive.sum().item<int64_t>(), 2);
  ASSERT_EQ(t.candidates.sizes(), (std::vector<int64_t>{1, 3, 2, 5, 13, 13}));
  EXPECT_EQ(t.candidate_valid.sum().item<int64_t>(), 3);
  // Anchor 0: label 0 in slot 0 and label 2 in slot 1, in file order; tw = ln(1 + eps) and ln(2 + eps).
  const auto shared = t.candidates[0][0].select(2, 3).select(2, 3);  // [M, 5]
  EXPECT_NEAR(shared[0][0].item<double>(), std::log((0.125 + 1e-6) / 0.875), 1e-6);
  EXPECT_NEAR(shared[0][2].item<double>(), 9.999995e-7, 1e-9);
  EXPECT_NEAR(shared[0][4].item<double>(), std::log((1.0 / 6 + 1e-6) / (5.0 / 6)), 1e-6);
  EXPECT_NEAR(shared[1][0].item<double>(), std::log((0.4375 + 1e-6) / 0.5625), 1e-6);
  EXPECT_NEAR(shared[1][2].item<double>(), 0.6931476805598203, 1e-6);
  EXPECT_EQ(t.candidate_weight[0][0][0][3][3].item<float>(), 0.5f);
  EXPECT_EQ(t.candidate_weight[0][0][1][3][3].item<float>(), 3.0f);
  EXPECT_TRUE(t.candidate_valid[0][0][1][3][3].item<bool>());
  // Anchor 1 holds label 1 alone: slot 1 is empty.
  EXPECT_TRUE(t.candidate_valid[0][1][0][3][3].item<bool>());
  EXPECT_FALSE(t.candidate_valid[0][1][1][3][3].item<bool>());
  EXPECT_EQ(t.candidate_weight[0][1][0][3][3].item<float>(), 0.25f);
  // The single-label targets are the central assignment's, the weight the anchor's largest.
  auto central = c;
  central.assignment = LabelAssignment::kCentral;
  const auto ct = encode_targets({image}, central, &weights);
  EXPECT_TRUE(torch::equal(t.positive, ct.positive));
  EXPECT_TRUE(torch::equal(t.offsets, ct.offsets));
  EXPECT_EQ(t.weight[0][0][3][3].item<float>(), 3.0f);
  EXPECT_FALSE(ct.candidates.defined());
  // A batch without labels still has one (empty) slot.
  const auto none = encode_targets({{}}, c);
  EXPECT_EQ(none.candidates.size(2), 1);
  EXPECT_EQ(none.candidate_valid.sum().item<int64_t>(), 0);
}

TEST(AnchorCoder, DecodeLayoutOfAHandBuiltOutput) {
  // k = 2 (theta_m 90), stride 16, a 2 x 3 grid: rows (i*3 + j)*2 + a.
  const auto c = config_of(2, 16);
  auto raw = torch::zeros({1, 12, 2, 3});
  // Cell (1, 2), anchor 1 (channels 6..11): confidence logit ln 3 -> 0.75, tx 0 -> cx (2 + 0.5)*16 = 40,
  // ty ln 3 -> cy (1 + 0.75)*16 = 28, tw ln 2 -> w 2 w_a, th ln 0.5 -> h_a / 2, ttheta -ln 3 -> (1 + 0.25)*90.
  const float ln3 = std::log(3.0f), ln2 = std::log(2.0f);
  raw[0][6][1][2] = ln3;
  raw[0][8][1][2] = ln3;
  raw[0][9][1][2] = ln2;
  raw[0][10][1][2] = -ln2;
  raw[0][11][1][2] = -ln3;
  const auto d = decode(raw, c);
  ASSERT_EQ(d.sizes(), (std::vector<int64_t>{1, 12, 6}));
  const std::vector<double> expected{0.75, 40, 28, 2 * c.anchor_w, c.anchor_h / 2, 112.5};
  for (int f = 0; f < 6; ++f) EXPECT_NEAR(d[0][11][f].item<double>(), expected[f], 1e-4) << f;
  // Every other row holds zeros: confidence 0.5, the cell centre, the anchor size, the bin centre.
  for (int64_t r = 0; r < 11; ++r) {
    const int64_t a = r % 2, cell = r / 2, i = cell / 3, j = cell % 3;
    const std::vector<double> e{0.5, (j + 0.5) * 16, (i + 0.5) * 16, c.anchor_w, c.anchor_h, (a + 0.5) * 90};
    for (int f = 0; f < 6; ++f) EXPECT_NEAR(d[0][r][f].item<double>(), e[f], 1e-4) << r << " " << f;
  }
}

// On the paper's square input and on a 4:3 one (416 x 320: a 13 x 10 or 26 x 20 grid).
TEST(AnchorCoder, EncodeDecodeRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0, 1), wd(5, 250), hd(3, 80), th(0, kPi);
  for (const ImageSize input : {ImageSize{416, 416}, ImageSize{416, 320}})
    for (int k : {1, 2, 3, 4, 9, 15}) {
      for (int stride : {16, 32}) {
        auto c = config_of(k, stride);
        c.input_size = input;
        const double width = input.width, height = input.height;
        std::vector<std::vector<Grasp>> labels;
        for (int n = 0; n < 60; ++n)
          labels.push_back({{unit(rng) * width, unit(rng) * height, wd(rng), hd(rng), th(rng)}});
        // Exact edges too: cell and bin boundaries, the first pixel and the far corner.
        labels.push_back({{0, 0, 80, 20, 0}});
        labels.push_back({{1.0 * stride, 2.0 * stride, 80, 20, kPi / k}});
        labels.push_back({{width, height, 80, 20, std::nextafter(kPi, 0.0)}});
        const auto t = encode_targets(labels, c);
        const auto decoded = decode(perfect_raw(t), c);
        const int64_t gw = c.grid_width();
        ASSERT_EQ(t.positive.sizes(), (std::vector<int64_t>{static_cast<int64_t>(labels.size()), k,
                                                            input.height / stride, input.width / stride}));
        for (size_t b = 0; b < labels.size(); ++b) {
          const Grasp& l = labels[b][0];
          const auto best = select_detections(decoded[b], 1);
          ASSERT_EQ(best.size(), 1u);
          const Grasp& p = best[0].grasp;
          EXPECT_NEAR(p.cx, l.cx, 1e-3) << input << " " << k << " " << stride << " " << b;
          EXPECT_NEAR(p.cy, l.cy, 1e-3) << input << " " << k << " " << stride << " " << b;
          EXPECT_NEAR(p.w, l.w, 1e-3) << input << " " << k << " " << stride << " " << b;
          EXPECT_NEAR(p.h, l.h, 1e-3) << input << " " << k << " " << stride << " " << b;
          EXPECT_LT(angle_distance_deg(p.theta * 180 / kPi, l.theta * 180 / kPi), 1e-3)
              << input << " " << k << " " << stride << " " << b;
          EXPECT_GE(p.theta, 0);
          EXPECT_LT(p.theta, kPi);
          // The winning row is the label's (cell, anchor): (i*Wg + j)*k + a.
          const auto hit = t.positive[b].nonzero();
          const int64_t a = hit[0][0].item<int64_t>(), i = hit[0][1].item<int64_t>(), j = hit[0][2].item<int64_t>();
          const int64_t row =
              (decoded[b].select(1, 0) == decoded[b].select(1, 0).max()).nonzero()[0][0].item<int64_t>();
          EXPECT_EQ(row, (i * gw + j) * k + a);
        }
      }
    }
}

TEST(AnchorCoder, DecodeIsBatchIndependentAndDifferentiable) {
  const auto c = config_of(3, 32);
  torch::manual_seed(3);
  const auto raw = torch::randn({3, 18, 13, 13}).requires_grad_();
  const auto all = decode(raw, c);
  ASSERT_EQ(all.sizes(), (std::vector<int64_t>{3, 13 * 13 * 3, 6}));
  for (int64_t b = 0; b < 3; ++b) EXPECT_TRUE(torch::allclose(all[b], decode(raw.narrow(0, b, 1), c)[0]));
  all.sum().backward();
  EXPECT_TRUE(torch::isfinite(raw.grad()).all().item<bool>());
  EXPECT_GT(raw.grad().abs().min().item<float>(), 0);  // every channel feeds one output
}

TEST(AnchorCoder, TracedDecodeFollowsBatchAndGridSize) {
  const auto c = config_of(3, 32);
  torch::manual_seed(4);
  const auto example = torch::randn({1, 18, 13, 13});
  auto traced = torch::jit::tracer::trace(
      {example}, [&](torch::jit::Stack in) -> torch::jit::Stack { return {decode(in[0].toTensor(), c)}; },
      [](const torch::autograd::Variable&) { return std::string(); }, /*strict=*/true);
  torch::jit::GraphFunction fn("decode", traced.first->graph, nullptr);
  for (auto sizes : {std::vector<int64_t>{1, 18, 13, 13}, {4, 18, 13, 13}, {2, 18, 26, 20}}) {
    const auto input = torch::randn(sizes);
    const auto out = fn({input}).toTensor();
    EXPECT_TRUE(torch::allclose(out, decode(input, c))) << input.sizes();
  }
}

// A batch of no images is encoded, decoded and scored as one of no rows, not an error.
TEST(AnchorCoder, EmptyBatchHasNoRows) {
  for (const LabelAssignment assignment : {LabelAssignment::kLast, LabelAssignment::kNearest}) {
    AnchorConfig c = config_of(3, 32);
    c.assignment = assignment;
    const AnchorTargets t = encode_targets({}, c);
    EXPECT_EQ(t.positive.size(0), 0);
    EXPECT_EQ(t.offsets.size(0), 0);
    EXPECT_EQ(t.candidates.defined(), assignment == LabelAssignment::kNearest);
  }
  const auto decoded = decode(torch::zeros({0, 18, 6, 8}), config_of(3, 32));
  EXPECT_EQ(decoded.sizes(), (std::vector<int64_t>{0, 6 * 8 * 3, 6}));
}

TEST(AnchorCoder, DecodeRejectsTheWrongChannelCount) {
  EXPECT_THROW(decode(torch::zeros({1, 12, 13, 13}), config_of(3, 32)), c10::Error);
}

TEST(AnchorCoder, SelectTopKAndThreshold) {
  // Confidences 0.2, 0.9, 0.5, 0.9, 0.1: most confident first, ties in row order.
  auto d = torch::zeros({5, 6});
  const std::vector<float> conf{0.2f, 0.9f, 0.5f, 0.9f, 0.1f};
  for (int r = 0; r < 5; ++r) {
    d[r][0] = conf[r];
    d[r][1] = 10 * r;  // cx marks the row
    d[r][2] = 1;
    d[r][3] = 50;
    d[r][4] = 10;
    d[r][5] = 45 * r;  // 0, 45, 90, 135, 180 degrees
  }
  auto rows_of = [](const std::vector<Detection>& ds) {
    std::vector<int> r;
    for (const auto& x : ds) r.push_back(static_cast<int>(std::lround(x.grasp.cx / 10)));
    return r;
  };
  EXPECT_EQ(rows_of(select_detections(d, 3)), (std::vector<int>{1, 3, 2}));
  EXPECT_EQ(rows_of(select_detections(d, 1)), (std::vector<int>{1}));
  EXPECT_EQ(rows_of(select_detections(d, 10)), (std::vector<int>{1, 3, 2, 0, 4}));
  EXPECT_EQ(rows_of(select_detections(d, 0, 0.5)), (std::vector<int>{1, 3, 2}));
  EXPECT_EQ(rows_of(select_detections(d, 0, 0.95)), (std::vector<int>{}));
  EXPECT_EQ(rows_of(select_detections(d, 0)), (std::vector<int>{1, 3, 2, 0, 4}));
  EXPECT_THROW(select_detections(d, -1), c10::Error);

  const auto all = select_detections(d, 0);
  EXPECT_NEAR(all[0].confidence, 0.9, 1e-6);
  EXPECT_DOUBLE_EQ(all[0].grasp.cy, 1);
  EXPECT_DOUBLE_EQ(all[0].grasp.w, 50);
  EXPECT_DOUBLE_EQ(all[0].grasp.h, 10);
  EXPECT_NEAR(all[0].grasp.theta, kPi / 4, 1e-12);
  EXPECT_NEAR(all[1].grasp.theta, 3 * kPi / 4, 1e-12);
  EXPECT_DOUBLE_EQ(all[4].grasp.theta, 0);  // 180 degrees wraps to 0
}

}  // namespace
}  // namespace ragrasp
