// Loading weights: the authors' layout strictly by name, ImageNet backbones, ragrasp checkpoints, and
// every way a file can fail to fit.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "imagenet_checkpoint.h"
#include "parity_weights.h"
#include "ragrasp/core/config.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/registry.h"
#include "test_support.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
const std::string kConfigs = std::string(RAGRASP_TEST_DATA) + "/../../configs";

ModelConfig small(const std::string& name) {
  auto c = load_config(kConfigs + "/" + name + ".yaml").model;
  c.input_size = square_input(160);
  return c;
}

// The model's own tensors under the authors' names, as their checkpoint would hold them.
PythonStateDict as_authors_dict(models::GraspNet& net) {
  PythonStateDict d;
  auto strip = [](const std::string& name) { return name.substr(name.find('.') + 1); };
  for (const auto& p : net->named_parameters()) d.entries.emplace_back(strip(p.key()), p.value().detach().clone());
  for (const auto& b : net->named_buffers()) d.entries.emplace_back(strip(b.key()), b.value().clone());
  return d;
}

std::string temp_path(const std::string& name) {
  return (fs::temp_directory_path() / ("ragrasp_weights_" + std::to_string(getpid()) + "_" + name)).string();
}

TEST(Weights, AuthorsLayoutRoundTrip) {
  auto source = build_model(small("ragt-3-3"));
  auto target = build_model(small("ragt-3-3"));
  const auto summary = load_authors_state_dict(target, as_authors_dict(source), "mem.pth");
  EXPECT_EQ(summary.loaded, static_cast<int>(as_authors_dict(source).entries.size()));
  torch::NoGradGuard no_grad;
  source->eval();
  target->eval();
  auto x = torch::rand({1, 3, 160, 160});
  EXPECT_TRUE(torch::equal(source->forward(x), target->forward(x)));
}

TEST(Weights, ShapeMismatchIsListed) {
  auto source = build_model(small("ragt-3-9"));
  auto target = build_model(small("ragt-3-3"));
  try {
    load_authors_state_dict(target, as_authors_dict(source), "nine.pth");
    FAIL() << "a RAGT-3/9 state dict loaded into RAGT-3/3";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("nine.pth"), std::string::npos) << what;
    EXPECT_NE(what.find("shape mismatches (2)"), std::string::npos) << what;
    EXPECT_NE(what.find("detector.detector.conv2_1x1.weight: file [54, 240, 1, 1] vs model [18, 240, 1, 1]"),
              std::string::npos)
        << what;
  }
}

TEST(Weights, MissingAndUnexpectedKeysAreListed) {
  auto net = build_model(small("ragt-3-3"));
  auto dict = as_authors_dict(net);
  dict.entries.erase(dict.entries.begin());  // conv_1.block.conv.weight
  dict.entries.emplace_back("neck.extra.weight", torch::zeros({3}));
  try {
    load_authors_state_dict(net, dict, "edited.pth");
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("missing keys (1):\n  backbone.conv_1.block.conv.weight"), std::string::npos) << what;
    EXPECT_NE(what.find("unexpected keys (1):\n  neck.extra.weight"), std::string::npos) << what;
  }
}

TEST(Weights, ImageNetBackboneLoadsIntoAnyHead) {
  auto source = build_model(small("ragt-3-3"));
  auto dict = as_authors_dict(source);
  // Keep the backbone and add what Apple's classifier checkpoint has beyond it.
  PythonStateDict imagenet;
  for (auto& e : dict.entries)
    if (e.first.rfind("conv_1.", 0) == 0 || e.first.rfind("layer_", 0) == 0) imagenet.entries.push_back(e);
  imagenet.entries.emplace_back("conv_1x1_exp.block.conv.weight", torch::zeros({640, 160, 1, 1}));
  imagenet.entries.emplace_back("classifier.fc.weight", torch::zeros({1000, 640}));
  auto rara = build_model(small("rara-3"));
  const auto summary = load_backbone_state_dict(rara, imagenet, "mobilevit_s.pt");
  EXPECT_EQ(summary.ignored.size(), 2u);
  EXPECT_EQ(summary.loaded, static_cast<int>(imagenet.entries.size()) - 2);
  auto a = source->backbone()->named_parameters(), b = rara->backbone()->named_parameters();
  for (const auto& p : a) EXPECT_TRUE(torch::equal(p.value(), b[p.key()])) << p.key();
}

// A file as Apple ships it (written the way torch.save writes): load_weights tells it apart as an ImageNet
// backbone, copies every backbone tensor, and leaves the head and the classifier alone.
TEST(Weights, ImageNetCheckpointFileLoadsIntoTheBackbone) {
  torch::manual_seed(1);
  auto source = build_model(small("ragt-3-3"));
  const std::string path = temp_path("mobilevit_s.pt");
  testing::write_imagenet_checkpoint(source, path);
  torch::manual_seed(2);
  auto target = build_model(small("rast-9"));
  const auto head_before = target->head().named_parameters().values()[0].clone();
  const LoadSummary summary = load_weights(target, path, "RAST-9");
  EXPECT_EQ(summary.kind, kImageNetBackbone);
  EXPECT_EQ(summary.ignored.size(), 3u);
  auto a = source->backbone()->named_parameters(), b = target->backbone()->named_parameters();
  for (const auto& p : a) EXPECT_TRUE(torch::equal(p.value(), b[p.key()])) << p.key();
  EXPECT_TRUE(torch::equal(head_before, target->head().named_parameters().values()[0]));
  fs::remove(path);
}

TEST(Weights, CheckpointRoundTripAndRefusals) {
  const auto config = small("rast-3");
  auto net = build_model(config);
  torch::optim::AdamW optimizer(net->parameters(), torch::optim::AdamWOptions(1e-3));
  CheckpointMeta meta;
  meta.model = config.name;
  meta.architecture = name_of(config.architecture);
  meta.anchors = config.anchors;
  meta.input_size = config.input_size;
  meta.anchor_w = 80.5;
  meta.anchor_h = 20.25;
  meta.epoch = 7;
  meta.best_accuracy = 0.5;
  meta.config_yaml = "model: {name: RAST-3}\n";
  const std::string path = temp_path("rast3.ckpt");
  save_checkpoint(path, net, &optimizer, meta);
  EXPECT_TRUE(is_ragrasp_checkpoint(path));

  auto copy = build_model(config);
  const auto read = load_checkpoint(path, copy, nullptr, "RAST-3");
  EXPECT_EQ(read.epoch, 7);
  EXPECT_DOUBLE_EQ(read.anchor_w, 80.5);
  EXPECT_EQ(read.config_yaml, meta.config_yaml);
  auto a = net->named_parameters(), b = copy->named_parameters();
  for (const auto& p : a) EXPECT_TRUE(torch::equal(p.value(), b[p.key()])) << p.key();

  // Another model's checkpoint.
  auto other = build_model(small("rast-9"));
  try {
    load_checkpoint(path, other, nullptr, "RAST-9");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a checkpoint of RAST-3, not of RAST-9"), std::string::npos) << e.what();
  }

  // A truncated file.
  const auto size = fs::file_size(path);
  const std::string cut = temp_path("cut.ckpt");
  fs::copy_file(path, cut, fs::copy_options::overwrite_existing);
  fs::resize_file(cut, size / 2);
  EXPECT_FALSE(is_ragrasp_checkpoint(cut));
  try {
    load_checkpoint(cut, copy, nullptr, "RAST-3");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(cut), std::string::npos);
  }
  // --weights on a truncated file names it too, whichever reader tries it.
  EXPECT_THROW(load_weights(copy, cut, "RAST-3"), std::runtime_error);
  fs::remove(path);
  fs::remove(cut);
}

// A non-square input is recorded as it is (format 3 adds the height beside input_size, the width).
TEST(Weights, CheckpointRecordsANonSquareInput) {
  auto config = small("rast-3");
  config.input_size = {160, 128};
  auto net = build_model(config);
  CheckpointMeta meta = checkpoint_meta_of(Config{"", config, {}});
  const std::string path = temp_path("rast3-160x128.ckpt");
  save_checkpoint(path, net, nullptr, meta);
  EXPECT_EQ(read_checkpoint_meta(path).input_size, (ImageSize{160, 128}));
  auto copy = build_model(config);
  EXPECT_EQ(load_checkpoint(path, copy, nullptr, "RAST-3").input_size, (ImageSize{160, 128}));
  fs::remove(path);
}

TEST(Weights, ParityCheckpointRefusesAnotherModel) {
  const char* path = test::parity_weights();
  if (!path) GTEST_SKIP() << test::kNoParityWeights;
  auto nine = build_model(load_config(kConfigs + "/ragt-3-9.yaml").model);
  EXPECT_THROW(load_weights(nine, path, "RAGT-3/9"), std::runtime_error);
  auto rast = build_model(load_config(kConfigs + "/rast-3.yaml").model);
  try {
    load_weights(rast, path, "RAST-3");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("unexpected keys"), std::string::npos);
  }
}

}  // namespace
}  // namespace ragrasp
