// int8 inference (ragrasp/deploy/int8_quantization.h, int8_calibration.h): which layers run quantised, batches,
// archives that load with plain torch::jit::load, the kept calibration, agreement with fp32 on the authors'
// parity checkpoint, and the CLI verbs end to end on a trained tiny run.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include <torch/csrc/jit/serialization/import.h>
#include <torch/script.h>

#include "cli_runner.h"
#include "parity_weights.h"
#include "ragrasp/core/config.h"
#include "ragrasp/core/files.h"
#include "ragrasp/deploy/batchnorm_folding.h"
#include "ragrasp/deploy/inference_engine.h"
#include "ragrasp/deploy/int8_calibration.h"
#include "ragrasp/deploy/int8_kernels.h"
#include "ragrasp/deploy/int8_quantization.h"
#include "ragrasp/deploy/torchscript_export.h"
#include "ragrasp/io/image_folder.h"
#include "ragrasp/io/image_tensor.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/registry.h"
#include "ragrasp/runtime/mixed_precision.h"
#include "random_net.h"
#include "test_support.h"
#include "tiny_training_set.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

const std::string kData = test::kTestData;

std::string temp(const std::string& name) { return test::temp_path("int8", name); }

// A model at 128 px with LibTorch's initialisation and random BatchNorm statistics (see test_deploy.cpp).
Config small_config(const std::string& name = "ragt-3-3") {
  Config c = load_config(test::kConfigs + "/" + name + ".yaml");
  c.model.input_size = square_input(128);
  c.model.init = Initialisation::kPytorch;
  return c;
}

using test::random_net;

std::vector<torch::Tensor> random_images(int n, int size, std::uint64_t seed = 3) {
  torch::manual_seed(seed);
  std::vector<torch::Tensor> out;
  for (int i = 0; i < n; ++i) out.push_back(torch::rand({1, 3, size, size}));
  return out;
}

// Images written to a folder, for the calibration files.
std::vector<std::string> image_files_of(const std::vector<torch::Tensor>& images, const std::string& dir) {
  fs::create_directories(dir);
  std::vector<std::string> files;
  for (std::size_t i = 0; i < images.size(); ++i) {
    const torch::Tensor hwc = (images[i][0].permute({1, 2, 0}).flip(2) * 255).round().to(torch::kUInt8).contiguous();
    const cv::Mat bgr(static_cast<int>(hwc.size(0)), static_cast<int>(hwc.size(1)), CV_8UC3, hwc.data_ptr());
    files.push_back(dir + "/image" + std::to_string(i) + ".png");
    cv::imwrite(files.back(), bgr);
  }
  return files;
}

torch::Tensor forward(torch::jit::Module& m, const torch::Tensor& x) {
  torch::InferenceMode guard;
  return m.forward({x}).toTensor();
}

torch::Tensor aten_quantized_mul(const torch::Tensor& a, const torch::Tensor& b, double scale, int64_t zero_point) {
  static const auto mul = c10::Dispatcher::singleton()
                              .findSchemaOrThrow("quantized::mul", "")
                              .typed<at::Tensor(at::Tensor, at::Tensor, double, int64_t)>();
  return mul.call(a, b, scale, zero_point);
}

TEST(Int8Kernels, QuantizeAndDequantizeGiveWhatATenGives) {
  select_int8_engine();
  torch::manual_seed(5);
  // Random values, values far outside the range, and exact ties (scale 1/4: k/4 + 1/8 lies halfway).
  const torch::Tensor random = torch::randn({2, 37, 19, 23}) * 3;
  const torch::Tensor ties = (torch::randint(-600, 600, {2, 37, 19, 23}) * 0.25 + 0.125).to(torch::kFloat);
  for (const torch::Tensor& x : {random, ties, random.contiguous(torch::MemoryFormat::ChannelsLast)})
    for (const auto& [scale, zero] : std::vector<std::pair<double, int64_t>>{{0.037, 121}, {0.25, 0}, {0.25, 200}}) {
      const torch::Tensor want = at::quantize_per_tensor(x, scale, zero, torch::kQUInt8);
      const torch::Tensor got = quantize_to_uint8(x, scale, zero, torch::kQUInt8);
      EXPECT_EQ(got.q_scale(), scale);
      EXPECT_EQ(got.q_zero_point(), zero);
      EXPECT_TRUE(got.is_contiguous(x.suggest_memory_format()));
      EXPECT_TRUE(torch::equal(got.int_repr(), want.int_repr())) << scale << " " << zero;
      EXPECT_TRUE(torch::equal(dequantize_uint8(want), want.dequantize())) << scale << " " << zero;
    }
}

TEST(Int8Kernels, QuantisedSiluIsTheTableOfTheOperatorsItReplaces) {
  select_int8_engine();
  torch::manual_seed(6);
  const torch::Tensor x = torch::randn({1, 64, 48, 48}).contiguous(torch::MemoryFormat::ChannelsLast) * 4;
  const torch::Tensor q = at::quantize_per_tensor(x, 0.05, 128, torch::kQUInt8);
  const torch::Tensor want = aten_quantized_mul(q, at::sigmoid(q), 0.03, 10).int_repr().to(torch::kInt);
  const torch::Tensor got = quantized_silu(q, 0.03, 10);
  EXPECT_EQ(got.q_scale(), 0.03);
  EXPECT_EQ(got.q_zero_point(), 10);
  const torch::Tensor diff = (got.int_repr().to(torch::kInt) - want).abs();
  EXPECT_LE(diff.max().item<int>(), 1);
  EXPECT_LT(diff.gt(0).sum().item<double>(), 1e-3 * static_cast<double>(diff.numel()));
  // And the float SiLU, to one level of the output.
  EXPECT_LE((got.dequantize() - torch::silu(q.dequantize())).abs().max().item<double>(), 0.03 + 1e-6);
}

class Int8EveryHead : public ::testing::TestWithParam<std::string> {};
INSTANTIATE_TEST_SUITE_P(Int8, Int8EveryHead, ::testing::Values("rara-3", "rast-9", "ragt-3-3"), [](const auto& info) {
  std::string name = info.param;
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
});

TEST_P(Int8EveryHead, EveryConvolutionAndLinearLayerRunsInInt8AndTheRestIsNamed) {
  const Config config = small_config(GetParam());
  models::GraspNet net = random_net(config.model);
  const AnchorConfig anchors = anchor_config_of(config.model);
  const auto images = random_images(4, 128);
  torch::jit::Module q = quantise_int8(config.model, net, anchors, images);
  int convs = 0, linears = 0, attentions = 0, transposed = 0;
  for (const auto& item : net->named_modules("", /*include_self=*/false)) {
    const std::string& name = item.key();
    const std::shared_ptr<torch::nn::Module>& m = item.value();
    // The head's transformer_encoder_layer is the template its layers were copied from, as in the authors'
    // model (its keys are in their checkpoints); forward never runs it.
    if (name.find("transformer_encoder_layer") != std::string::npos) continue;
    convs += m->as<torch::nn::Conv2d>() != nullptr;
    transposed += m->as<torch::nn::ConvTranspose2d>() != nullptr;
    linears += m->as<torch::nn::Linear>() != nullptr;
    attentions += m->named_parameters(/*recurse=*/false).contains("in_proj_weight");
  }
  const Int8Summary s = summarise_int8(q);
  EXPECT_EQ(s.convolutions, convs);
  // The head's attention projects its input with a bare weight (in_proj_weight, as PyTorch's
  // MultiheadAttention): a linear layer too.
  EXPECT_EQ(s.linears, linears + attentions);
  EXPECT_EQ(s.in_float.count("aten::conv2d"), 0u) << s.float_list();
  EXPECT_EQ(s.in_float.count("aten::linear"), 0u) << s.float_list();
  EXPECT_GT(s.in_float.count("aten::matmul"), 0u) << s.float_list();  // attention products stay in float
  // RARA's transposed convolution too (LibTorch quantises those per tensor only).
  EXPECT_EQ(s.in_float.count("aten::conv_transpose2d") ? s.in_float.at("aten::conv_transpose2d") : 0, transposed);
  // Close to fp32, though random weights are the worst case for ranges observed on 4 images.
  torch::NoGradGuard no_grad;
  const torch::Tensor want = net->forward(images[0]);
  const torch::Tensor got = forward(q, images[0]);
  ASSERT_TRUE(got.sizes().equals(want.sizes()));
  const double correlation =
      torch::corrcoef(torch::stack({got.flatten(), want.flatten()})).index({0, 1}).item<double>();
  EXPECT_GT(correlation, 0.95);
}

TEST(Int8, AnyBatchSizeGivesEachImageItsOwnResultAndTheArchiveLoadsWithPlainTorch) {
  const Config config = small_config();
  models::GraspNet net = random_net(config.model, 2);
  const AnchorConfig anchors = anchor_config_of(config.model);
  torch::jit::Module q = quantise_int8(config.model, net, anchors, random_images(2, 128));
  const auto x = torch::cat(random_images(3, 128, 9));
  const torch::Tensor batch = forward(q, x);
  for (int64_t i = 0; i < 3; ++i) EXPECT_TRUE(torch::equal(batch[i], forward(q, x.slice(0, i, i + 1))[0])) << i;
  const std::string path = temp("random.int8.pt");
  ArchiveInfo info = archive_info_of(config.model.name, anchors);
  info.precision = Precision::kInt8;
  save_archive(q, info, path);
  torch::jit::Module loaded = torch::jit::load(path);
  EXPECT_TRUE(torch::equal(forward(loaded, x), batch));
  ArchiveInfo read;
  load_archive(path, &read);
  EXPECT_EQ(read.precision, Precision::kInt8);
  // Decoding around the quantised net: the library's decode of its raw output.
  torch::jit::Module decoding = with_decoding(q, anchors);
  EXPECT_TRUE(torch::allclose(forward(decoding, x), decode(batch, anchors)));
  fs::remove(path);
}

TEST(Int8, KeptCalibrationIsReusedOnlyForTheSameWeightsAndImages) {
  const Config config = small_config();
  models::GraspNet net = random_net(config.model, 4);
  const AnchorConfig anchors = anchor_config_of(config.model);
  const std::string dir = test::fresh_temp_dir("int8", "kept");
  Int8Calibration c;
  c.images = image_files_of(random_images(3, 128), dir);
  c.source = "three random images";
  c.cache = dir + "/best.int8.pt";
  bool kept = true;
  torch::jit::Module first = calibrated_int8(config.model, net, anchors, c, &kept);
  EXPECT_FALSE(kept);
  ASSERT_TRUE(fs::is_regular_file(c.cache));
  torch::jit::Module again = calibrated_int8(config.model, net, anchors, c, &kept);
  EXPECT_TRUE(kept);
  const auto x = random_images(1, 128, 11)[0];
  EXPECT_TRUE(torch::equal(forward(first, x), forward(again, x)));
  ArchiveInfo info;
  load_archive(c.cache, &info);
  EXPECT_EQ(info.calibration, "three random images");
  EXPECT_EQ(info.int8_key, int8_key(net, c.images));
  // Other images, or other weights: calibrated again.
  Int8Calibration fewer = c;
  fewer.images.pop_back();
  calibrated_int8(config.model, net, anchors, fewer, &kept);
  EXPECT_FALSE(kept);
  {
    torch::NoGradGuard no_grad;
    net->parameters().front().add_(0.01);
  }
  calibrated_int8(config.model, net, anchors, fewer, &kept);
  EXPECT_FALSE(kept);
  calibrated_int8(config.model, net, anchors, fewer, &kept);
  EXPECT_TRUE(kept);
  // The same file names holding other images (smaller ones, so that the sizes differ too): calibrated again.
  image_files_of(random_images(2, 96, 5), dir);
  calibrated_int8(config.model, net, anchors, fewer, &kept);
  EXPECT_FALSE(kept);
  fs::remove_all(dir);
}

TEST(Int8, CalibrationImagesComeFromTheRunOrTheNamedFolder) {
  const std::string prepared = testing::TinyTrainingSet::get().prepared;
  const Int8Calibration from_set = calibration_for("", prepared);
  const PreparedDataset set = load_prepared(prepared);
  ASSERT_EQ(from_set.images.size(), set.train.size());  // fewer than kCalibrationImages: all of them
  for (std::size_t i = 0; i < set.train.size(); ++i) EXPECT_EQ(from_set.images[i], set.train[i].image_path);
  EXPECT_EQ(from_set.cache, "");
  const std::string folder = prepared + "/images/" + set.train.front().subset;
  EXPECT_FALSE(calibration_for("", folder).images.empty());
  try {
    calibration_for(kData + "/tiny_state_dict.pth", "");
    FAIL() << "calibrated without images";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--calibrate DIR"), std::string::npos) << e.what();
  }
  try {
    calibration_for("", kData + "/no-such-folder");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-folder: --calibrate: no such folder"), std::string::npos) << e.what();
  }
}

TEST(Int8, EngineRefusesWhatCannotRunInt8) {
  const Config config = small_config();
  InferenceOptions options;
  options.precision = Precision::kInt8;
  options.path = InferencePath::kEagerOptimized;
  try {
    InferenceEngine(config.model, random_net(config.model), anchor_config_of(config.model), options);
    FAIL() << "int8 ran eagerly";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("int8 runs on the torchscript path"), std::string::npos) << e.what();
  }
  EXPECT_THROW(precision_for(Precision::kInt8, torch::Device(torch::kCUDA, 0)), std::invalid_argument);
  EXPECT_THROW(config_from_yaml("model:\n  name: RAGT-3/3\ntrain:\n  precision: int8\n", "int8.yaml"), ConfigError);
}

// The authors' RAGT-3/3 on the two reference images at 416 px: the int8 engine keeps fp32's most confident box.
TEST(Int8, ParityCheckpointKeepsTheTopGraspOfTheReferenceImages) {
  if (!test::parity_weights()) GTEST_SKIP() << test::kNoParityWeights;
  const Config config = load_config(test::kConfigs + "/ragt-3-3.yaml");
  models::GraspNet net = build_model(config.model);
  load_weights(net, test::parity_weights(), config.model.name);
  net->eval();
  const AnchorConfig anchors = anchor_config_of(config.model);
  const std::vector<std::string> images = {kData + "/example_sss_000009r_416.png",
                                           kData + "/example_nss_000035r_416.png"};
  InferenceOptions fp32;
  InferenceOptions int8;
  int8.precision = Precision::kInt8;
  int8.calibration.images = images;
  const std::vector<std::string> cornell = image_files(kData + "/realdata/cornell_preprocessed224/Images");
  int8.calibration.images.insert(int8.calibration.images.end(), cornell.begin(), cornell.begin() + 7);
  int8.calibration.source = "the reference images and 7 Cornell images";
  InferenceEngine reference(config.model, net, anchors, fp32);
  InferenceEngine quantised(config.model, net, anchors, int8);
  EXPECT_NE(quantised.description().find("int8"), std::string::npos);
  for (const std::string& image : images) {
    const torch::Tensor x = image_to_tensor(read_image(image)).unsqueeze(0);
    const Detection want = select_detections(reference.decoded(x)[0], 1).front();
    const Detection got = select_detections(quantised.decoded(x)[0], 1).front();
    EXPECT_NEAR(got.confidence, want.confidence, 0.05) << image;
    if (int8_activation_levels() == 256) {
      EXPECT_EQ(got.row, want.row) << image;
    } else {
      // 7-bit activations (no VNNI) may pick a near-tie: fp32's next boxes here are 0.011 less confident.
      // It must still be one of fp32's boxes within that tolerance of its best.
      const torch::Tensor fp32 = reference.decoded(x)[0];
      EXPECT_GE(fp32[got.row][0].item<double>(), want.confidence - 0.05) << image;
    }
  }
}

// train -> evaluate / detect / export --precision int8 on the tiny set, as a user runs them.
TEST(CliInt8, EvaluateDetectAndExportATrainedRun) {
  const std::string dir = test::fresh_temp_dir("int8", "cli");
  const std::string config = testing::tiny_config(dir, 1, "  init: pytorch\n");
  const auto train = test::run_ragrasp("train " + config + " --data " + testing::TinyTrainingSet::get().prepared +
                                       " --detections 0 --out " + dir);
  ASSERT_EQ(train.code, 0) << train.output;
  const std::string run = dir + "/tiny-ragt-3-1";
  const auto evaluate =
      test::run_ragrasp("evaluate --checkpoint " + run + " --precision int8 --json " + dir + "/int8.json");
  ASSERT_EQ(evaluate.code, 0) << evaluate.output;
  EXPECT_NE(evaluate.output.find("calibrated on the 8 training images of the run"), std::string::npos)
      << evaluate.output;
  EXPECT_NE(evaluate.output.find("int8 against fp32"), std::string::npos) << evaluate.output;
  const auto json = test::read_json_file(dir + "/int8.json");
  ASSERT_TRUE(json.contains("precision_cost")) << json.dump();
  EXPECT_EQ(json["precision_cost"]["precision"], "int8");
  EXPECT_EQ(json["precision_cost"]["images"], 4);
  EXPECT_TRUE(fs::is_regular_file(run + "/best.int8.pt"));
  const auto again = test::run_ragrasp("detect --config " + config + " --weights " + run + "/best.ckpt --image " +
                                       kData + "/example_sss_000009r_416.png --precision int8 --out " + dir +
                                       "/grasps.png --json " + dir + "/grasps.json");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("kept in " + run + "/best.int8.pt"), std::string::npos) << again.output;
  const auto exported = test::run_ragrasp("export " + config + " --weights " + run + "/best.ckpt --precision int8 " +
                                          "--decode --out " + dir + "/tiny.int8.pt");
  ASSERT_EQ(exported.code, 0) << exported.output;
  // The calibration that evaluate kept is the one the archive holds, not made again.
  EXPECT_NE(exported.output.find("kept in " + run + "/best.int8.pt"), std::string::npos) << exported.output;
  torch::jit::ExtraFilesMap extra{{kArchiveInfoFile, ""}};
  torch::jit::Module archive = torch::jit::load(dir + "/tiny.int8.pt", c10::nullopt, extra);
  const ArchiveInfo info = parse_archive_info(extra[kArchiveInfoFile], "tiny.int8.pt");
  EXPECT_EQ(info.precision, Precision::kInt8);
  EXPECT_TRUE(info.decoded);
  const torch::Tensor boxes = forward(archive, torch::rand({2, 3, testing::kTinyInput, testing::kTinyInput}));
  EXPECT_EQ(boxes.size(0), 2);
  EXPECT_EQ(boxes.size(2), 6);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ragrasp
