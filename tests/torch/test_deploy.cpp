// Deployment: BatchNorm folding, TorchScript tracing and freezing, the inference paths, `ragrasp export`,
// the best_grasp example program and `ragrasp bench`. Every path must give the eager model's output (within
// 1e-4) on random weights whose BatchNorm statistics are random too, so that folding does real work. Small
// inputs (160 px, 64 px for the sweep over all twenty) keep the tests quick.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <torch/csrc/jit/serialization/import.h>

#include "cli_runner.h"
#include "models/batch_norm.h"
#include "ragrasp/core/config.h"
#include "ragrasp/deploy/batchnorm_folding.h"
#include "ragrasp/deploy/fused_attention.h"
#include "ragrasp/deploy/inference_engine.h"
#include "ragrasp/deploy/predictor.h"
#include "ragrasp/deploy/torchscript_export.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/ram/flip_average.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/device.h"
#include "ragrasp/runtime/mixed_precision.h"
#include "random_net.h"
#include "test_support.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;
using test::read_json_file;
using test::run_ragrasp;

const std::string kData = test::kTestData;
using test::kConfigs;
constexpr double kTolerance = 1e-4;

std::string temp(const std::string& name) { return test::temp_path("deploy", name); }

// The paths compared here are tested on untrained nets in eval mode. With the paper configs' initialisation
// (kaiming-normal, gain sqrt 2) such a net, whose BatchNorms do not normalise yet, grows its outputs layer by
// layer until RAST's overflow; LibTorch's initialisation keeps them at the scale of a trained net.
Config small_config(const std::string& name, int size = 160) {
  Config c = load_config(kConfigs + "/" + name + ".yaml");
  c.model.input_size = square_input(size);
  c.model.init = Initialisation::kPytorch;
  return c;
}

// A config file at another input size, for the CLI.
std::string small_config_file(const std::string& name, int size = 160) {
  const std::string path = temp(name + "_" + std::to_string(size) + ".yaml");
  std::ofstream(path) << "base: " << fs::absolute(kConfigs + "/" + name + ".yaml").string()
                      << "\nmodel:\n  input_size: " << size << "\n  init: pytorch\n";
  return path;
}

using test::random_net;

// Random weights saved as a ragrasp checkpoint.
std::string random_checkpoint(const Config& config, const std::string& name, std::uint64_t seed = 1) {
  models::GraspNet net = random_net(config.model, seed);
  const CheckpointMeta meta = checkpoint_meta_of(config);
  const std::string path = temp(name + ".ckpt");
  save_checkpoint(path, net, nullptr, meta);
  return path;
}

torch::Tensor eager_raw(models::GraspNet& net, const torch::Tensor& x) {
  torch::NoGradGuard no_grad;
  net->eval();
  return net->forward(x);
}

double max_diff(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<double>(); }

int count_nodes(const torch::jit::Module& m, const std::string& kind) {
  int n = 0;
  for (const auto* node : m.get_method("forward").graph()->nodes()) n += node->kind().toQualString() == kind;
  return n;
}

std::set<std::string> eager_names(models::GraspNet& net) {
  std::set<std::string> names;
  for (const auto& p : net->named_parameters()) names.insert(p.key());
  for (const auto& b : net->named_buffers()) names.insert(b.key());
  return names;
}

// The parameter and buffer names of a TorchScript module.
std::set<std::string> module_names(const torch::jit::Module& m) {
  std::set<std::string> names;
  for (const auto& p : m.named_parameters()) names.insert(p.name);
  for (const auto& b : m.named_buffers()) names.insert(b.name);
  return names;
}

// One model of each head.
class EveryHead : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Deploy, EveryHead, ::testing::Values("rara-3", "rast-9", "ragt-2-3", "ragt-3-3"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

TEST_P(EveryHead, FoldedCopyMatchesEagerAndLeavesTheModelAlone) {
  const Config config = small_config(GetParam());
  models::GraspNet net = random_net(config.model);
  const auto names = eager_names(net);
  const auto x = torch::rand({2, 3, 160, 160});
  const torch::Tensor before = eager_raw(net, x);
  FoldSummary summary;
  models::GraspNet folded = folded_copy(config.model, net, &summary);
  EXPECT_GT(summary.folded, 50);
  // Only RARA's BatchNorm after its transposed convolution is not in a Sequential after a Conv2d.
  EXPECT_EQ(summary.kept, GetParam() == "rara-3" ? 1 : 0);
  int left = 0;
  for (const auto& m : folded->modules()) left += dynamic_cast<models::SyncableBatchNorm2dImpl*>(m.get()) != nullptr;
  EXPECT_EQ(left, summary.kept);
  EXPECT_LT(max_diff(eager_raw(folded, x), before), kTolerance);
  // The checkpoint model keeps its names and its output.
  EXPECT_EQ(eager_names(net), names);
  EXPECT_TRUE(torch::equal(eager_raw(net, x), before));
}

// Module::to() moves registered parameters only: a folded bias held by the member alone would stay behind (on
// the CPU while the weights go to a GPU).
TEST(BatchNormFolding, FoldedBiasesAreRegisteredParameters) {
  const Config config = small_config("ragt-2-3");
  models::GraspNet net = random_net(config.model);
  models::GraspNet folded = folded_copy(config.model, net);
  folded->to(torch::kFloat64);
  int convs = 0;
  for (const auto& item : folded->named_modules()) {
    const auto* conv = item.value()->as<torch::nn::Conv2dImpl>();
    if (conv == nullptr || !conv->options.bias()) continue;
    ++convs;
    const auto parameters = item.value()->named_parameters(/*recurse=*/false);
    ASSERT_TRUE(parameters.contains("bias")) << item.key();
    EXPECT_TRUE(parameters["bias"].is_same(conv->bias)) << item.key();
    EXPECT_EQ(conv->bias.scalar_type(), torch::kFloat64) << item.key();
  }
  EXPECT_GT(convs, 50);
}

TEST_P(EveryHead, TracedModuleHoldsTheEagerNamesAndTakesAnyBatch) {
  const Config config = small_config(GetParam());
  models::GraspNet net = random_net(config.model);
  const AnchorConfig anchors = anchor_config_of(config.model);
  torch::jit::Module traced = trace_grasp_net(net, anchors, /*decode=*/false);
  EXPECT_EQ(module_names(traced), eager_names(net));
  // The tracer ran on a batch of one; a batch of three goes through the same graph.
  const auto x = torch::rand({3, 3, 160, 160});
  torch::NoGradGuard no_grad;
  EXPECT_LT(max_diff(traced.forward({x}).toTensor(), eager_raw(net, x)), kTolerance);
  EXPECT_TRUE(net->parameters().front().requires_grad());  // the tracer's changes are undone
}

TEST_P(EveryHead, FrozenModuleFoldsBatchNormAndMatchesEager) {
  const Config config = small_config(GetParam());
  models::GraspNet net = random_net(config.model);
  const AnchorConfig anchors = anchor_config_of(config.model);
  const torch::jit::Module frozen = freeze_grasp_module(trace_grasp_net(net, anchors, false));
  EXPECT_GT(count_nodes(trace_grasp_net(net, anchors, false), "aten::batch_norm"), 50);
  // freeze folds BatchNorm into ordinary convolutions; RARA's one after a transposed convolution stays.
  EXPECT_EQ(count_nodes(frozen, "aten::batch_norm"), GetParam() == "rara-3" ? 1 : 0);
  EXPECT_EQ(count_nodes(frozen, "aten::silu"), 0);
  EXPECT_EQ(count_nodes(frozen, "aten::dropout"), 0);
  const auto x = torch::rand({2, 3, 160, 160});
  torch::jit::Module m = frozen;
  torch::NoGradGuard no_grad;
  EXPECT_LT(max_diff(m.forward({x}).toTensor(), eager_raw(net, x)), kTolerance);
}

TEST_P(EveryHead, EveryInferencePathMatchesEager) {
  const Config config = small_config(GetParam());
  models::GraspNet net = random_net(config.model);
  const AnchorConfig anchors = anchor_config_of(config.model);
  const auto x = torch::rand({2, 3, 160, 160});
  const torch::Tensor want = eager_raw(net, x);
  const torch::Tensor want_boxes = decode(want, anchors);
  for (auto path : {InferencePath::kEager, InferencePath::kEagerOptimized, InferencePath::kTorchScript}) {
    InferenceOptions options;
    options.path = path;
    InferenceEngine engine(config.model, net, anchors, options);
    const torch::Tensor got = engine.raw(x);
    ASSERT_EQ(got.sizes(), want.sizes()) << name_of(path);
    EXPECT_LT(max_diff(got, want), kTolerance) << engine.description();
    EXPECT_LT(max_relative_difference(engine.decoded(x), want_boxes), kTolerance) << engine.description();
    // The single image of a batch of one as well (the engine was warmed up at batch 1, measured at 2).
    EXPECT_LT(max_diff(engine.raw(x.narrow(0, 1, 1)), want.narrow(0, 1, 1)), kTolerance) << engine.description();
  }
}

// With flip averaging every path gives the eager model's flip average, and so does the traced wrapper that
// export writes, at a batch other than its own trace's, after a save and a plain torch::jit::load.
TEST(FlipAveraging, EveryPathAndTheArchiveAverageAsTheEagerModelDoes) {
  const Config config = small_config("ragt-3-3");
  models::GraspNet net = random_net(config.model);
  const AnchorConfig anchors = anchor_config_of(config.model);
  const auto x = torch::rand({3, 3, 160, 160});
  const torch::Tensor want =
      flip_averaged_raw([&](const torch::Tensor& v) { return eager_raw(net, v); }, x, anchors.anchors);
  EXPECT_GT(max_diff(want, eager_raw(net, x)), 1e-3);  // the flips do change the output
  for (auto path : {InferencePath::kEager, InferencePath::kEagerOptimized, InferencePath::kTorchScript}) {
    InferenceOptions options;
    options.path = path;
    options.flip_average = true;
    InferenceEngine engine(config.model, net, anchors, options);
    EXPECT_LT(max_diff(engine.raw(x), want), kTolerance) << engine.description();
    EXPECT_NE(engine.description().find("averaged with its three flips"), std::string::npos) << engine.description();
  }
  const torch::jit::Module averaging =
      with_flip_averaging(freeze_grasp_module(trace_grasp_net(net, anchors, /*decode=*/false)), anchors);
  ArchiveInfo info = archive_info_of(config.model.name, anchors);
  info.flip_average = true;
  const std::string out = temp("flips.pt");
  save_archive(averaging, info, out);
  ArchiveInfo read;
  torch::jit::Module loaded = load_archive(out, &read);
  EXPECT_TRUE(read.flip_average);
  torch::NoGradGuard no_grad;
  EXPECT_LT(max_diff(loaded.forward({x}).toTensor(), want), kTolerance);
  EXPECT_LT(max_diff(loaded.forward({x.narrow(0, 1, 1)}).toTensor(), want.narrow(0, 1, 1)), kTolerance);
}

// The fused CPU attention computes what the traced graph does, for MobileViT's [B, 4, N, d] and
// transformer-sized inputs, strided views included; the engine's graph holds one per attention layer.
TEST(FusedAttention, MatchesSoftmaxOfProducts) {
  torch::manual_seed(5);
  for (const auto& shape : std::vector<std::vector<int64_t>>{{2, 4, 169, 36}, {1, 4, 49, 60}, {3, 7, 5}}) {
    const auto q = torch::randn(shape) * 2, k = torch::randn(shape), v = torch::randn(shape);
    const auto want = torch::matmul(torch::softmax(torch::matmul(q, k.transpose(-1, -2)), -1), v);
    EXPECT_LT(max_diff(attention(q, k, v), want), 1e-5) << c10::str(q.sizes());
    // Permuted (non-contiguous) inputs, as the traced split of a fused qkv projection gives.
    const auto qt = q.transpose(-1, -2).contiguous().transpose(-1, -2);
    EXPECT_LT(max_diff(attention(qt, k, v), want), 1e-5);
  }
  const Config config = small_config("ragt-3-3");
  InferenceEngine engine(config.model, random_net(config.model), anchor_config_of(config.model));
  // MobileViT-S: 2 + 4 + 3 transformer layers; RAGT-3: 4 more.
  EXPECT_NE(engine.description().find("13 attentions fused"), std::string::npos) << engine.description();
}

TEST(InferenceEngine, TorchScriptTakesOnlyItsInputSize) {
  const Config config = small_config("ragt-3-3");
  InferenceEngine engine(config.model, random_net(config.model), anchor_config_of(config.model));
  try {
    engine.raw(torch::rand({1, 3, 128, 128}));
    FAIL() << "a 128 px image went through a graph traced at 160";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("traced at 160x160; got 128x128"), std::string::npos) << e.what();
  }
}

TEST(InferenceEngine, OptionsAreCheckedAndNamed) {
  const Config config = small_config("rast-9");
  InferenceOptions options;
  options.precision = Precision::kFloat16;
  try {
    InferenceEngine(config.model, random_net(config.model), anchor_config_of(config.model), options);
    FAIL() << "fp16 ran on the CPU";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("needs a GPU"), std::string::npos) << e.what();
  }
  // bf16 on the CPU: where it has bf16 instructions, else fp32 and a sentence saying why.
  options.precision = Precision::kBFloat16;
  for (const InferencePath path : {InferencePath::kEagerOptimized, InferencePath::kTorchScript}) {
    options.path = path;
    models::GraspNet net = random_net(config.model);
    InferenceEngine engine(config.model, net, anchor_config_of(config.model), options);
    if (cpu_has_fast_bf16()) {
      EXPECT_EQ(engine.options().precision, Precision::kBFloat16);
      const auto x = torch::rand({1, 3, 160, 160});
      const torch::Tensor want = eager_raw(net, x), got = engine.raw(x);
      EXPECT_EQ(got.scalar_type(), torch::kFloat);
      // bf16 keeps 8 bits of mantissa: the largest error measured was 0.7 % of the largest output (both paths, on
      // AVX512-BF16); the bound leaves four times that for other bf16 kernels (AMX).
      EXPECT_LT((got - want).abs().max().item<double>(), 0.03 * want.abs().max().item<double>());
    } else {
      EXPECT_EQ(engine.options().precision, Precision::kFloat32);
      EXPECT_NE(engine.description().find(why_bf16_is_slow()), std::string::npos) << engine.description();
    }
  }
  EXPECT_EQ(parse_choice<InferencePath>("eager-optimized", "inference path"), InferencePath::kEagerOptimized);
  EXPECT_EQ(parse_choice<Precision>("bf16", "precision"), Precision::kBFloat16);
  try {
    parse_choice<InferencePath>("fast", "inference path");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("unknown inference path 'fast' (allowed: eager, eager-optimized or torchscript)"),
        std::string::npos);
  }
  if (!torch::cuda::is_available()) EXPECT_THROW(parse_device("cuda"), std::invalid_argument);
  EXPECT_TRUE(parse_device("cpu").is_cpu());
}

// Tracing and freezing work for each of the twenty configurations (64 px keeps it quick).
TEST(TorchScript, AllTwentyTraceFreezeAndMatchEager) {
  int checked = 0;
  for (const auto& entry : fs::directory_iterator(kConfigs)) {
    if (entry.path().extension() != ".yaml") continue;
    const Config config = small_config(entry.path().stem().string(), 64);
    models::GraspNet net = random_net(config.model);
    const AnchorConfig anchors = anchor_config_of(config.model);
    torch::jit::Module frozen = freeze_grasp_module(trace_grasp_net(net, anchors, /*decode=*/true));
    const auto x = torch::rand({2, 3, 64, 64});
    torch::NoGradGuard no_grad;
    const torch::Tensor want = decode(eager_raw(net, x), anchors);
    const torch::Tensor got = frozen.forward({x}).toTensor();
    ASSERT_EQ(got.sizes(), want.sizes()) << config.model.name;
    EXPECT_LT(max_relative_difference(got, want), kTolerance) << config.model.name;
    ++checked;
  }
  EXPECT_EQ(checked, 20);
}

TEST(CliExport, RawArchiveLoadsWithoutRagraspAndMatchesEager) {
  const Config config = small_config("ragt-3-3");
  const std::string weights = random_checkpoint(config, "ragt33"), out = temp("ragt33.pt");
  const auto run = run_ragrasp("export " + small_config_file("ragt-3-3") + " --weights " + weights + " --out " + out);
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("check: the loaded archive against the eager model"), std::string::npos) << run.output;
  // Plain torch::jit::load, as a deployment would.
  torch::jit::ExtraFilesMap extra{{kArchiveInfoFile, ""}};
  torch::jit::Module loaded = torch::jit::load(out, torch::kCPU, extra);
  const ArchiveInfo info = parse_archive_info(extra[kArchiveInfoFile], out);
  EXPECT_EQ(info.model, "RAGT-3/3");
  EXPECT_EQ(info.input_size, square_input(160));
  EXPECT_EQ(info.anchors, 3);
  EXPECT_EQ(info.stride, 32);
  EXPECT_FALSE(info.decoded);
  EXPECT_TRUE(info.frozen);
  models::GraspNet net = build_model(config.model);
  load_checkpoint(weights, net, nullptr, "RAGT-3/3");
  const auto x = torch::rand({3, 3, 160, 160});
  torch::NoGradGuard no_grad;
  EXPECT_LT(max_diff(loaded.forward({x}).toTensor(), eager_raw(net, x)), kTolerance);
  // optimize_for_inference after loading (what the engine and the example do) keeps the output.
  torch::jit::Module optimised = torch::jit::optimize_for_inference(loaded);
  EXPECT_LT(max_diff(optimised.forward({x}).toTensor(), eager_raw(net, x)), kTolerance);
  // No temporary file is left beside the archive.
  const std::string tmp_prefix = fs::path(out).filename().string() + ".tmp.";
  for (const auto& e : fs::directory_iterator(fs::path(out).parent_path()))
    EXPECT_NE(e.path().filename().string().rfind(tmp_prefix, 0), 0u) << e.path();
  fs::remove(out);
  fs::remove(weights);
}

TEST(CliExport, UnfrozenArchiveKeepsTheEagerNames) {
  const Config config = small_config("rara-3");
  const std::string weights = random_checkpoint(config, "rara3"), out = temp("rara3.pt");
  const auto run =
      run_ragrasp("export " + small_config_file("rara-3") + " --weights " + weights + " --out " + out + " --no-freeze");
  ASSERT_EQ(run.code, 0) << run.output;
  ArchiveInfo info;
  torch::jit::Module loaded = load_archive(out, &info);
  EXPECT_FALSE(info.frozen);
  models::GraspNet net = build_model(config.model);
  load_checkpoint(weights, net, nullptr, "RARA-3");
  EXPECT_EQ(module_names(loaded), eager_names(net));
  const auto x = torch::rand({2, 3, 160, 160});
  torch::NoGradGuard no_grad;
  EXPECT_LT(max_diff(loaded.forward({x}).toTensor(), eager_raw(net, x)), kTolerance);
  fs::remove(out);
  fs::remove(weights);
}

// --decode: the archive returns boxes, and the example program (LibTorch and OpenCV only) finds the same best
// grasp as ragrasp's own eager model.
// The example program against the predictor: at a square input (the image padded at the bottom) and at the
// camera's 4:3 shape (the main job's 256 x 192, no padding), whose ragrasp.json gives [width, height].
class ExampleProgram : public ::testing::TestWithParam<ImageSize> {};

INSTANTIATE_TEST_SUITE_P(CliExport, ExampleProgram, ::testing::Values(ImageSize{160, 160}, ImageSize{256, 192}),
                         [](const auto& info) { return to_string(info.param); });

TEST_P(ExampleProgram, ReadsTheDecodedArchiveAndFindsThePredictorsGrasp) {
  const ImageSize input = GetParam();
  Config config = small_config("rast-9");
  config.model.input_size = input;
  const std::string tag = "rast9_" + to_string(input);
  const std::string config_file = temp(tag + ".yaml");
  std::ofstream(config_file) << "base: " << fs::absolute(kConfigs + "/rast-9.yaml").string()
                             << "\nmodel:\n  input_size: [" << input.width << ", " << input.height
                             << "]\n  init: pytorch\n";
  const std::string weights = random_checkpoint(config, tag, 3), out = temp(tag + ".pt");
  const auto run = run_ragrasp("export " + config_file + " --weights " + weights + " --out " + out + " --decode");
  ASSERT_EQ(run.code, 0) << run.output;
  ArchiveInfo info;
  torch::jit::Module loaded = load_archive(out, &info);
  EXPECT_TRUE(info.decoded);
  EXPECT_EQ(info.input_size, input);
  models::GraspNet net = build_model(config.model);
  load_checkpoint(weights, net, nullptr, "RAST-9");
  const AnchorConfig anchors = anchor_config_of(config.model);
  const auto x = torch::rand({2, 3, input.height, input.width});
  torch::Tensor boxes;
  {
    torch::NoGradGuard no_grad;
    boxes = loaded.forward({x}).toTensor();
  }
  ASSERT_EQ(boxes.sizes(), (std::vector<int64_t>{2, (input.width / 16) * (input.height / 16) * 9, 6}));
  EXPECT_LT(max_relative_difference(boxes, decode(eager_raw(net, x), anchors)), kTolerance);

  // A 640x480 image, letterboxed by the example as by ragrasp.
  cv::Mat example = cv::imread(kData + "/example_sss_000009r_416.png"), big;
  cv::resize(example, big, cv::Size(640, 640), 0, 0, cv::INTER_CUBIC);
  const std::string image = temp(tag + "_wide.png"), drawn = temp(tag + "_best.png");
  cv::imwrite(image, big(cv::Rect(0, 0, 640, 480)));
  const std::string command =
      std::string("'") + RAGRASP_BEST_GRASP_BINARY + "' " + out + " " + image + " " + drawn + " 2>&1";
  std::string output;
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buffer[4096];
  for (size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  ASSERT_EQ(pclose(pipe), 0) << output;
  const auto at = output.find("best grasp: confidence");
  ASSERT_NE(at, std::string::npos) << output;
  double conf = 0, cx = 0, cy = 0, w = 0, h = 0, theta = 0;
  ASSERT_EQ(std::sscanf(output.c_str() + at, "best grasp: confidence %lf cx %lf cy %lf w %lf h %lf theta %lf", &conf,
                        &cx, &cy, &w, &h, &theta),
            6)
      << output;

  InferenceOptions eager;
  eager.path = InferencePath::kEager;
  Predictor predictor(config, weights, eager);
  DetectOptions best;
  best.nms.max_grasps = 1;
  const ImageDetections want = predictor.detect(cv::imread(image), best);
  ASSERT_EQ(want.detections.size(), 1u);
  const Grasp& g = want.detections[0].grasp;
  EXPECT_NEAR(conf, want.detections[0].confidence, 1e-4);
  EXPECT_NEAR(cx, g.cx, 0.02);
  EXPECT_NEAR(cy, g.cy, 0.02);
  EXPECT_NEAR(w, g.w, 0.02);
  EXPECT_NEAR(h, g.h, 0.02);
  // The example prints theta as decoded, in [0, 180]; the predictor wraps it into [0, 180).
  EXPECT_NEAR(std::fmod(theta, 180.0), g.theta * 180.0 / kPi, 0.01);
  const cv::Mat picture = cv::imread(drawn);
  EXPECT_EQ(picture.cols, 640);
  EXPECT_EQ(picture.rows, 480);
  for (const auto& f : {out, weights, image, drawn, config_file}) fs::remove(f);
}

TEST(CliExport, ErrorsNameTheFileAndTheProblem) {
  const std::string config = small_config_file("rast-9");
  const std::string out = temp("never.pt");
  auto run = run_ragrasp("export " + config + " --weights " + temp("missing.ckpt") + " --out " + out);
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.output.find("missing.ckpt: no such weights file"), std::string::npos) << run.output;

  const std::string other = random_checkpoint(small_config("ragt-3-3"), "other");
  run = run_ragrasp("export " + config + " --weights " + other + " --out " + out);
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.output.find("RAGT-3/3"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("RAST-9"), std::string::npos) << run.output;

  const std::string weights = random_checkpoint(small_config("rast-9"), "rast9_ok");
  const std::string nowhere = temp("no_such_folder") + "/model.pt";
  run = run_ragrasp("export " + config + " --weights " + weights + " --out " + nowhere);
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.output.find(nowhere + ": cannot write: no such folder"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out));

  // Not an archive at all.
  try {
    load_archive(config);
    FAIL() << "a YAML file loaded as an archive";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(config + ": not a TorchScript archive"), std::string::npos) << e.what();
  }
  try {
    load_archive(temp("absent.pt"));
    FAIL() << "a missing archive loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("absent.pt: no such archive"), std::string::npos);
  }
  for (const auto& f : {other, weights}) fs::remove(f);
}

// --precision int8 applies to every path: those that cannot run it say so and the others are measured.
TEST(CliBench, APrecisionAPathCannotRunLeavesThatPathOut) {
  const std::string json = temp("bench_int8.json");
  const auto run = run_ragrasp("bench " + small_config_file("ragt-2-3") +
                               " --precision int8 --paths eager,torchscript --batches 1 --seconds 0 --min-runs 1 "
                               "--train-batch 0 --data-images 0 --peak-size 0 --json " +
                               json);
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("eager: not measured: int8 runs on the torchscript path only"), std::string::npos)
      << run.output;
  const auto report = read_json_file(json);
  ASSERT_EQ(report["rows"].size(), 1u) << run.output;
  EXPECT_EQ(report["rows"][0]["path"], "torchscript");
  fs::remove(json);
}

TEST(CliBench, PrintsEveryPathAndWritesTheJson) {
  const std::string json = temp("bench.json");
  const auto run = run_ragrasp("bench " + small_config_file("ragt-2-3") +
                               " --batches 1,2 --seconds 0 --min-runs 2 --train-batch 2 --train-steps 1 "
                               "--data-images 2 --profile 5 --peak-size 256 --json " +
                               json);
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("peak: a 256x256 float matrix product"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("| torchscript | 1 |"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("largest operators, torchscript"), std::string::npos) << run.output;
  const auto report = read_json_file(json);
  EXPECT_EQ(report["model"], "RAGT-2/3");
  EXPECT_EQ(report["input"], 160);
  // The fp32 paths, int8, and bf16 where this CPU has bf16 instructions (else a line says why not).
  ASSERT_EQ(report["rows"].size(), cpu_has_fast_bf16() ? 12u : 10u);
  if (!cpu_has_fast_bf16())
    EXPECT_NE(run.output.find("torchscript:bf16: not measured"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("| torchscript:int8 | 1 |"), std::string::npos) << run.output;
  std::set<std::pair<std::string, int>> seen;
  for (const auto& row : report["rows"]) {
    const std::string path = row["path"].get<std::string>();
    seen.insert({path, row["batch"].get<int>()});
    EXPECT_GT(row["images_per_s"].get<double>(), 0);
    EXPECT_LE(row["latency_ms_p50"].get<double>(), row["latency_ms_p95"].get<double>());
    if (path.find(':') == std::string::npos) EXPECT_LT(row["max_abs_diff"].get<double>(), kTolerance) << row.dump();
  }
  for (const char* path : {"eager-default", "eager", "eager-optimized", "torchscript", "torchscript:int8"})
    for (int batch : {1, 2}) EXPECT_TRUE(seen.count({path, batch})) << path << " " << batch;
  EXPECT_GE(report["libtorch_default_threads"].get<int>(), 1);
  EXPECT_GT(report["train_images_per_s"].get<double>(), 0);
  EXPECT_GT(report["data_ms_per_image"].get<double>(), 0);
  EXPECT_GT(report["peak_gmacs_per_s"].get<double>(), 0);
  EXPECT_EQ(report["peak_matmul_size"], 256);
  // The training step's profile: its phases in the order the step runs them (clipping only where the config
  // clips), each once per step, and its five largest operators, largest first.
  std::vector<std::string> phases;
  for (const auto& phase : report["train_profile"]["phases"]) {
    phases.push_back(phase["name"].get<std::string>());
    EXPECT_EQ(phase["calls"].get<double>(), 1) << phase.dump();
  }
  const std::vector<std::string> expected = {"train_step::targets", "train_step::forward", "train_step::backward",
                                             "train_step::optimizer"};
  std::vector<std::string> without_clip_and_average;
  for (const auto& p : phases)
    if (p != "train_step::clip" && p != "train_step::weight_average") without_clip_and_average.push_back(p);
  EXPECT_EQ(without_clip_and_average, expected) << run.output;
  const auto& operators = report["train_profile"]["operators"];
  ASSERT_EQ(operators.size(), 5u);
  for (std::size_t i = 1; i < operators.size(); ++i)
    EXPECT_GE(operators[i - 1]["self_ms"].get<double>(), operators[i]["self_ms"].get<double>());
  EXPECT_NE(run.output.find("| train_step::backward |"), std::string::npos) << run.output;
  fs::remove(json);
}

}  // namespace
}  // namespace ragrasp
