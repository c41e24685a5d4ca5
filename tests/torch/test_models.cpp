// The model zoo: all twenty configs build and run, sizes meet Table 2, and the RAGT-3 layout is the authors'.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include <unistd.h>
#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "models/global_transformer.h"
#include "models/initialisation.h"
#include "models/mobilevit_transformer.h"
#include "models/res_block.h"
#include "ragrasp/analysis/model_info.h"
#include "ragrasp/core/config.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
const std::string kConfigs = std::string(RAGRASP_TEST_DATA) + "/../../configs";

std::vector<std::string> all_configs() {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(kConfigs))
    if (e.path().extension() == ".yaml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ModelZoo, TwentyConfigsOfTheFourArchitectures) {
  const auto paths = all_configs();
  ASSERT_EQ(paths.size(), 20u);
  std::map<Architecture, std::set<int>> anchors;
  for (const auto& p : paths) {
    const auto c = load_config(p);
    anchors[c.model.architecture].insert(c.model.anchors);
  }
  EXPECT_EQ(anchors[Architecture::kRara], (std::set<int>{1, 3, 4, 9, 15}));
  EXPECT_EQ(anchors[Architecture::kRast], (std::set<int>{1, 2, 3, 9, 15}));
  EXPECT_EQ(anchors[Architecture::kRagt2], (std::set<int>{1, 3, 4, 9, 15}));
  EXPECT_EQ(anchors[Architecture::kRagt3], (std::set<int>{1, 3, 4, 9, 15}));
}

TEST(ModelZoo, TableOneSettings) {
  const auto rast9 = load_config(kConfigs + "/rast-9.yaml");
  EXPECT_EQ(rast9.model.name, "RAST-9");
  EXPECT_EQ(rast9.train.batch_size, 75);
  EXPECT_DOUBLE_EQ(rast9.train.loss.neg, 0.002);
  const auto ragt = load_config(kConfigs + "/ragt-3-15.yaml");
  EXPECT_EQ(ragt.train.batch_size, 75);
  EXPECT_DOUBLE_EQ(ragt.train.loss.neg, 0.006);
  EXPECT_DOUBLE_EQ(ragt.model.anchor_w, 85.72);
}

// Every paper config trains with the authors' recipe: their initialisation, dropouts, AdamW (torch's
// defaults: the code, not the paper's printed beta2 0.99), constant lr 1e-3 and 8 views of every image.
TEST(ModelZoo, PaperConfigsRunTheAuthorsRecipe) {
  for (const auto& path : all_configs()) {
    const Config c = load_config(path);
    EXPECT_EQ(c.model.init, Initialisation::kAuthors) << path;
    EXPECT_DOUBLE_EQ(c.model.dropout, 0.1) << path;
    EXPECT_TRUE(c.model.pretrained.empty()) << path;
    EXPECT_EQ(c.train.epoch_views, EpochViews::kAll) << path;
    EXPECT_EQ(c.train.epochs, 30) << path;
    const OptimizerConfig& o = c.train.optimizer;
    EXPECT_DOUBLE_EQ(o.lr, 1e-3) << path;
    EXPECT_DOUBLE_EQ(o.beta1, 0.9) << path;
    EXPECT_DOUBLE_EQ(o.beta2, 0.999) << path;
    EXPECT_DOUBLE_EQ(o.eps, 1e-8) << path;
    EXPECT_DOUBLE_EQ(o.weight_decay, 0.01) << path;
    EXPECT_EQ(o.clip_grad_norm, 0) << path;
    EXPECT_EQ(c.train.schedule.decay, LrDecay::kConstant) << path;
    EXPECT_EQ(c.train.ema_decay, 0) << path;
    EXPECT_EQ(c.train.precision, Precision::kFloat32) << path;
  }
}

// RAGT-2 keeps RAGT-3's transformer (the paper's text): d 240, ffn 480.
TEST(ModelZoo, RagtTwoKeepsTheRagtThreeTransformer) {
  const auto ragt2 = load_config(kConfigs + "/ragt-2-3.yaml").model;
  EXPECT_EQ(ragt2.head.at("width"), 240);
  EXPECT_EQ(ragt2.head.at("ffn_dim"), 480);
  auto net = build_model(ragt2);
  const auto params = net->named_parameters();
  EXPECT_EQ(params["head.transformer_encoder.transformer_encoder.layers.0.linear1.weight"].sizes(),
            (std::vector<int64_t>{480, 240}));
}

// The main job's config (scripts/main_job.sh) is RAGT-3/3 itself, with only the training recipe changed.
TEST(ModelZoo, QuickConfigIsRagt33WithTheMainJobsRecipe) {
  const auto quick = load_config(kConfigs + "/quick/ragt-3-3.yaml");
  const auto paper = load_config(kConfigs + "/ragt-3-3.yaml");
  EXPECT_EQ(quick.model.name, "RAGT-3/3");
  EXPECT_EQ(quick.model.architecture, paper.model.architecture);
  EXPECT_EQ(quick.model.anchors, 3);
  EXPECT_EQ(quick.model.head, paper.model.head);
  EXPECT_EQ(quick.model.input_size, (ImageSize{256, 192}));  // the built-in scenes' 4:3, unpadded
  EXPECT_TRUE(quick.model.flip_average);                     // the job's figure is what its model predicts
  EXPECT_FALSE(paper.model.flip_average);
  EXPECT_EQ(quick.train.assignment, LabelAssignment::kNearest);
  EXPECT_EQ(quick.train.schedule.decay, LrDecay::kCosine);
  EXPECT_GT(quick.train.schedule.warmup_steps, 0);
  EXPECT_GT(quick.train.optimizer.clip_grad_norm, 0);
  EXPECT_EQ(paper.train.schedule.decay, LrDecay::kConstant);
  EXPECT_EQ(paper.train.schedule.warmup_steps, 0);
}

// The job's recipe, listed after any paper config, changes the training and the input, not the model.
TEST(ModelZoo, TheMainJobsRecipeAppliesToAnyPaperConfig) {
  const Config job = load_config(kConfigs + "/quick/ragt-3-3.yaml");
  const std::string job_train = YAML::Dump(YAML::Load(config_to_yaml(job))["train"]);
  const fs::path dir = fs::temp_directory_path() / ("ragrasp_recipe_" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (const char* name : {"rast-9", "rara-1", "ragt-2-15"}) {
    const std::string paper_path = fs::canonical(kConfigs + "/" + name + ".yaml").string();
    const std::string path = (dir / (std::string(name) + ".yaml")).string();
    std::ofstream(path) << "base: [" << paper_path << ", " << fs::canonical(kConfigs + "/quick/recipe.yaml").string()
                        << "]\n";
    const Config paper = load_config(paper_path), quick = load_config(path);
    EXPECT_EQ(quick.model.name, paper.model.name);
    EXPECT_EQ(quick.model.architecture, paper.model.architecture);
    EXPECT_EQ(quick.model.anchors, paper.model.anchors);
    EXPECT_EQ(quick.model.head, paper.model.head);
    EXPECT_EQ(quick.model.input_size, job.model.input_size);
    EXPECT_EQ(quick.model.init, job.model.init);
    EXPECT_EQ(quick.model.dropout, job.model.dropout);
    EXPECT_EQ(quick.model.flip_average, job.model.flip_average);
    EXPECT_EQ(YAML::Dump(YAML::Load(config_to_yaml(quick))["train"]), job_train) << name;
    EXPECT_NE(YAML::Dump(YAML::Load(config_to_yaml(paper))["train"]), job_train) << name;
  }
  fs::remove_all(dir);
}

// Every config runs a forward pass at 416 and at 160 with the grid its stride gives.
TEST(ModelZoo, EveryModelRunsAtTwoInputSizes) {
  torch::NoGradGuard no_grad;
  for (const auto& path : all_configs()) {
    auto config = load_config(path).model;
    const int stride = stride_of(config.architecture);
    for (int size : {416, 160}) {
      config.input_size = square_input(size);
      auto net = build_model(config);
      net->eval();
      const auto out = net->forward(torch::rand({1, 3, size, size}));
      EXPECT_EQ(out.sizes(), (std::vector<int64_t>{1, 6 * config.anchors, size / stride, size / stride}))
          << config.name << " at " << size;
      EXPECT_TRUE(torch::isfinite(out).all().item<bool>()) << config.name;
    }
  }
}

// A 4:3 input (256 x 192, a camera image without padding): every architecture gives a grid of that shape.
TEST(ModelZoo, EachArchitectureTakesANonSquareInput) {
  torch::NoGradGuard no_grad;
  for (const char* name : {"ragt-3-3", "ragt-2-3", "rast-3", "rara-3"}) {
    auto config = load_config(kConfigs + "/" + name + ".yaml").model;
    config.input_size = {256, 192};
    const int stride = stride_of(config.architecture);
    auto net = build_model(config);
    net->eval();
    const auto out = net->forward(torch::rand({2, 3, 192, 256}));
    EXPECT_EQ(out.sizes(), (std::vector<int64_t>{2, 6 * config.anchors, 192 / stride, 256 / stride})) << name;
    EXPECT_TRUE(torch::isfinite(out).all().item<bool>()) << name;
  }
}

TEST(ModelZoo, CopyingWeightsNamesTheTensorThatDiffersAndAMissingHeadWidth) {
  auto three = load_config(kConfigs + "/ragt-3-3.yaml").model, nine = load_config(kConfigs + "/ragt-3-9.yaml").model,
       two = load_config(kConfigs + "/ragt-2-3.yaml").model;
  three.input_size = nine.input_size = two.input_size = square_input(64);
  models::GraspNet a = build_model(three), b = build_model(nine), c = build_model(two);
  const auto error_of = [](models::GraspNet& from, models::GraspNet& to) -> std::string {
    try {
      copy_weights(from, to);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  // The detector's last layer has 6 channels an anchor: 18 for three anchors, 54 for nine.
  const std::string shapes = error_of(a, b);
  EXPECT_NE(shapes.find("is [18, "), std::string::npos) << shapes;
  EXPECT_NE(shapes.find("in the source, [54, "), std::string::npos) << shapes;
  // RAGT-2 has no stride-8 path: a tensor of RAGT-3's head is missing from it.
  const std::string missing = error_of(a, c);
  EXPECT_NE(missing.find("copy_weights: the target has no tensor 'head."), std::string::npos) << missing;
  EXPECT_EQ(error_of(a, a), "");
  ModelConfig bare = three;
  bare.head.erase("ffn_dim");
  try {
    build_model(bare);
    ADD_FAILURE() << "a head without its ffn_dim was built";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no model.head.ffn_dim"), std::string::npos) << e.what();
  }
}

TEST(ModelZoo, BatchesAreIndependentInEvalMode) {
  torch::NoGradGuard no_grad;
  auto config = load_config(kConfigs + "/rast-3.yaml").model;
  config.input_size = square_input(160);
  auto net = build_model(config);
  net->eval();
  auto x = torch::rand({3, 3, 160, 160});
  auto batched = net->forward(x);
  auto single = net->forward(x.narrow(0, 1, 1));
  // Relative to the output's scale: batched and single convolutions add in another order.
  const double scale = std::max(1.0, single.abs().max().item<double>());
  EXPECT_LT((batched.narrow(0, 1, 1) - single).abs().max().item<double>(), 1e-4 * scale);
}

struct SizeTarget {
  const char* config;
  double parameters, gmacs;
};

TEST(ModelZoo, SizesMeetTableTwo) {
  const SizeTarget targets[] = {
      {"ragt-3-3", 17.77e6, 8.39}, {"ragt-2-3", 17.94e6, 6.88}, {"rast-3", 19.64e6, 10.55}, {"rara-3", 17.96e6, 13.45}};
  for (const auto& t : targets) {
    const auto config = load_config(kConfigs + "/" + t.config + ".yaml").model;
    auto net = build_model(config);
    const auto info = describe_model(config, net);
    EXPECT_NEAR(info.parameters, t.parameters, 0.01 * t.parameters) << t.config;
    EXPECT_NEAR(info.macs.counted() / 1e9, t.gmacs, 0.05 * t.gmacs) << t.config;
  }
}

TEST(ModelZoo, RagtThreeThreeHasTheAuthorsParameterCount) {
  const auto config = load_config(kConfigs + "/ragt-3-3.yaml").model;
  auto net = build_model(config);
  const auto info = describe_model(config, net);
  EXPECT_EQ(info.parameters, 17765890);
  // The unused template layer: 4*240^2 + 4*240 (attention) + 2*240*480 + 480 + 240 (ffn) + 4*240 (norms).
  EXPECT_EQ(info.parameters - info.parameters_used, 4 * 240 * 240 + 4 * 240 + 2 * 240 * 480 + 480 + 240 + 4 * 240);
}

// The authors' 560 keys, mapped into ragrasp's names, are exactly the model's parameters and buffers.
TEST(ModelZoo, RagtThreeLayoutIsTheAuthorsLayout) {
  std::ifstream in(std::string(RAGRASP_TEST_DATA) + "/ragt33_state_dict_keys.json");
  const auto keys = nlohmann::json::parse(in)["keys"];
  ASSERT_EQ(keys.size(), 560u);
  auto net = build_model(load_config(kConfigs + "/ragt-3-3.yaml").model);
  std::map<std::string, std::vector<int64_t>> ours;
  for (const auto& p : net->named_parameters()) ours[p.key()] = p.value().sizes().vec();
  for (const auto& b : net->named_buffers()) ours[b.key()] = b.value().sizes().vec();
  EXPECT_EQ(ours.size(), keys.size());
  for (const auto& k : keys) {
    const std::string name = ragrasp_name_for(k[0].get<std::string>());
    ASSERT_TRUE(ours.count(name)) << k[0];
    EXPECT_EQ(ours[name], k[1].get<std::vector<int64_t>>()) << k[0];
  }
}

TEST(ModelZoo, SinusoidalCodeIsTheStoredOne) {
  const auto pe = models::sinusoidal_position_code(169, 240);
  EXPECT_EQ(pe.sizes(), (std::vector<int64_t>{1, 169, 240}));
  EXPECT_NEAR(pe[0][0][0].item<double>(), 0.0, 1e-7);  // sin(0)
  EXPECT_NEAR(pe[0][0][1].item<double>(), 1.0, 1e-7);  // cos(0)
  EXPECT_NEAR(pe[0][5][0].item<double>(), std::sin(5.0), 1e-6);
  EXPECT_NEAR(pe[0][5][3].item<double>(), std::cos(5.0 / std::pow(10000.0, 2.0 / 240)), 1e-6);
}

TEST(Initialisation, ZeroResidualStartsAResBlockAsItsShortcut) {
  torch::manual_seed(3);
  models::ResBlock block(models::ResBlockOptions(8, 4));
  const auto x = torch::randn({2, 8, 5, 5});
  EXPECT_FALSE(torch::allclose(block->forward(x), torch::silu(x), 1e-4, 1e-4));
  EXPECT_EQ(models::initialise(*block, Initialisation::kZeroResidual), 1);
  EXPECT_TRUE(torch::allclose(block->forward(x), torch::silu(x)));
}

// Against a PyTorch-default build from the same seed, zero_residual changes exactly the last BatchNorm
// scale of RAGT-3/3's 15 residual branches: the 13 ResBlocks (two ConvSets of 4, the Detector's 5) and
// layer_2's two MV2 blocks with a shortcut.
TEST(Initialisation, ZeroResidualChangesOnlyTheResidualBranchScales) {
  auto config = load_config(kConfigs + "/ragt-3-3.yaml").model;
  config.input_size = square_input(128);
  config.init = Initialisation::kPytorch;
  torch::manual_seed(5);
  auto plain = build_model(config);
  config.init = Initialisation::kZeroResidual;
  torch::manual_seed(5);
  auto zeroed = build_model(config);
  const auto plain_params = plain->named_parameters();
  std::vector<std::string> changed;
  for (const auto& p : zeroed->named_parameters()) {
    if (torch::equal(p.value(), plain_params[p.key()])) continue;
    changed.push_back(p.key());
    EXPECT_EQ(p.value().abs().sum().item<double>(), 0) << p.key();
  }
  ASSERT_EQ(changed.size(), 15u);
  const auto ends_with = [](const std::string& s, const std::string& end) {
    return s.size() >= end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
  };
  for (const auto& name : changed)
    EXPECT_TRUE(ends_with(name, "res_conv_block.4.weight") || ends_with(name, "red_1x1.block.norm.weight")) << name;
  EXPECT_EQ(models::initialise(*plain, Initialisation::kPytorch), 0);
}

// PyTorch's trunc_normal_ with bounds at +-1 standard deviation: every value inside, and the truncated normal's
// standard deviation sqrt(1 - 2 phi(1) / (2 Phi(1) - 1)) = 0.5396.
TEST(Initialisation, TruncatedNormalHasTheTruncatedMoments) {
  torch::manual_seed(1);
  auto t = torch::empty({200000});
  models::truncated_normal_(t, 3.0, 2.0, 1.0, 5.0);
  EXPECT_GE(t.min().item<double>(), 1.0);
  EXPECT_LE(t.max().item<double>(), 5.0);
  EXPECT_NEAR(t.mean().item<double>(), 3.0, 0.01);
  EXPECT_NEAR(t.std().item<double>(), 2.0 * 0.5396, 0.01);
}

// A fresh RAGT-3/3 with init: authors has the authors' layer statistics: every Conv2d kaiming-normal with
// fan_out (std sqrt(2 / fan_out)), every Linear std 0.02, every bias 0, every norm 1 / 0; the global
// transformer's fused input projection keeps PyTorch's xavier-uniform start, as in the authors' code.
TEST(Initialisation, AuthorsSchemeGivesEveryLayerTheAuthorsStatistics) {
  auto config = load_config(kConfigs + "/ragt-3-3.yaml").model;
  config.input_size = square_input(128);
  ASSERT_EQ(config.init, Initialisation::kAuthors);
  torch::manual_seed(2);
  auto net = build_model(config);
  int convs = 0, linears = 0, norms = 0;
  for (const auto& item : net->named_modules()) {
    const std::string& name = item.key();
    const auto& module = item.value();
    if (const auto* conv = module->as<torch::nn::Conv2dImpl>()) {
      const auto w = conv->weight;
      const double fan_out = static_cast<double>(w.size(0) * w.size(2) * w.size(3));
      if (w.numel() >= 4096) {  // enough values for a sample standard deviation within 5 %
        EXPECT_NEAR(w.std().item<double>(), std::sqrt(2 / fan_out), 0.05 * std::sqrt(2 / fan_out)) << name;
        EXPECT_NEAR(w.mean().item<double>(), 0, 0.1 * std::sqrt(2 / fan_out)) << name;
        ++convs;
      }
      if (conv->bias.defined()) EXPECT_EQ(conv->bias.abs().max().item<double>(), 0) << name;
    } else if (const auto* linear = module->as<torch::nn::LinearImpl>()) {
      EXPECT_NEAR(linear->weight.std().item<double>(), 0.02, 0.002) << name;
      EXPECT_LE(linear->weight.abs().max().item<double>(), 2.0) << name;
      EXPECT_EQ(linear->bias.abs().max().item<double>(), 0) << name;
      ++linears;
    } else if (const auto* norm = module->as<torch::nn::LayerNormImpl>()) {
      EXPECT_TRUE(torch::all(norm->weight == 1).item<bool>()) << name;
      EXPECT_TRUE(torch::all(norm->bias == 0).item<bool>()) << name;
      ++norms;
    }
  }
  EXPECT_GT(convs, 50);
  EXPECT_EQ(linears, 9 * 4 + 5 * 3);  // MobileViT: 9 layers x (qkv, out, 2 FFN); global: 5 encoder layers x 3
  EXPECT_GT(norms, 20);
  // The detector's last conv: kaiming-normal with fan_out = 6k, about 9x larger than LibTorch's default.
  const auto last = net->named_parameters()["head.detector.detector.conv2_1x1.weight"];
  EXPECT_NEAR(last.std().item<double>(), std::sqrt(2.0 / 18), 0.1 * std::sqrt(2.0 / 18));
  // PyTorch's MultiheadAttention input projection: a bare parameter, left xavier-uniform.
  const auto in_proj =
      net->named_parameters()["head.transformer_encoder.transformer_encoder.layers.0.self_attn.in_proj_weight"];
  EXPECT_LE(in_proj.abs().max().item<double>(), std::sqrt(6.0 / (240 + 720)) + 1e-6);
  EXPECT_GT(in_proj.std().item<double>(), 0.03);  // not 0.02: not the Linear scheme
}

// The authors' dropouts by default: 0.1 after attention and after the FFN, none between the MobileViT FFN's
// linear layers.
TEST(Initialisation, MobileViTTransformerHasTheAuthorsDropouts) {
  models::MobileViTTransformer layer(models::MobileViTTransformerOptions(64, 128));
  std::map<std::string, double> rates;
  for (const auto& item : layer->named_modules())
    if (const auto* dropout = item.value()->as<torch::nn::DropoutImpl>()) rates[item.key()] = dropout->options.p();
  const std::map<std::string, double> expected{
      {"pre_norm_mha.2", 0.1}, {"pre_norm_ffn.3", 0.0}, {"pre_norm_ffn.5", 0.1}};
  EXPECT_EQ(rates, expected);
  // The FFN's linear layers keep the authors' indices: pre_norm_ffn.1 and .4.
  EXPECT_EQ(layer->named_parameters()["pre_norm_ffn.4.weight"].sizes(), (std::vector<int64_t>{64, 128}));
}

}  // namespace
}  // namespace ragrasp
