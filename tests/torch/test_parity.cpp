// Parity with the authors' code: their RAGT-3/3 checkpoint layout, loaded by name, computes the raw head
// output and the decoded boxes that their Python model computes (parity_weights.h,
// tests/data/ragt33_parity_expected.json).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "parity_weights.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/anchor_coder.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp {
namespace {

const std::string kData = RAGRASP_TEST_DATA;

nlohmann::json expected() {
  std::ifstream in(kData + "/ragt33_parity_expected.json");
  return nlohmann::json::parse(in);
}

class Parity : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::parity_weights()) GTEST_SKIP() << test::kNoParityWeights;
    config_ = load_config(kData + "/../../configs/ragt-3-3.yaml").model;
    net_ = build_model(config_);
    const auto summary = load_weights(net_, test::parity_weights(), config_.name);
    ASSERT_EQ(summary.kind, kAuthorsModel);
    net_->eval();
    torch::NoGradGuard no_grad;
    raw_ = net_->forward(image_to_tensor(read_image(kData + "/example_sss_000009r_416.png")).unsqueeze(0));
  }

  ModelConfig config_;
  models::GraspNet net_{nullptr};
  torch::Tensor raw_;
};

TEST_F(Parity, RawHeadMatchesTheAuthorsCode) {
  const auto want = expected()["raw_head"];
  ASSERT_EQ(raw_.sizes(), (std::vector<int64_t>{1, 18, 13, 13}));
  const auto head = raw_[0].contiguous();
  auto raw = head.accessor<float, 3>();
  double worst = 0;
  for (int c = 0; c < 18; ++c)
    for (int i = 0; i < 13; ++i)
      for (int j = 0; j < 13; ++j) worst = std::max(worst, std::abs(raw[c][i][j] - want[c][i][j].get<double>()));
  EXPECT_LT(worst, 1e-4);
  EXPECT_NEAR(raw_.mean().item<double>(), expected()["raw_mean"].get<double>(), 1e-5);
}

TEST_F(Parity, Top20BoxesMatchTheAuthorsCode) {
  AnchorConfig anchors;
  anchors.anchors = 3;
  anchors.anchor_w = 85.72;
  anchors.anchor_h = 19.15;
  anchors.stride = 32;
  anchors.input_size = square_input(416);
  const auto detections = select_detections(decode(raw_, anchors)[0], 20);
  const auto want = expected()["top20"];
  ASSERT_EQ(detections.size(), want.size());
  for (size_t n = 0; n < detections.size(); ++n) {
    const auto& d = detections[n];
    EXPECT_NEAR(d.confidence, want[n][0].get<double>(), 1e-5) << "box " << n;
    EXPECT_NEAR(d.grasp.cx, want[n][1].get<double>(), 1e-3) << "box " << n;
    EXPECT_NEAR(d.grasp.cy, want[n][2].get<double>(), 1e-3) << "box " << n;
    EXPECT_NEAR(d.grasp.w, want[n][3].get<double>(), 1e-3) << "box " << n;
    EXPECT_NEAR(d.grasp.h, want[n][4].get<double>(), 1e-3) << "box " << n;
    EXPECT_NEAR(d.grasp.theta * 180.0 / kPi, want[n][5].get<double>(), 1e-3) << "box " << n;
  }
}

}  // namespace
}  // namespace ragrasp
