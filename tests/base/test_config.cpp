// Config errors name the file, the key and what is allowed.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "ragrasp/core/config.h"

namespace ragrasp {
namespace {

namespace fs = std::filesystem;

class ConfigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("ragrasp_config_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    write("base.yaml", "model:\n  architecture: rast\n  anchors: 3\ntrain:\n  batch_size: 70\n");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
    return (dir_ / name).string();
  }

  std::string error_of(const std::string& name, const std::string& text) {
    const auto path = write(name, text);
    try {
      load_config(path);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

TEST_F(ConfigFiles, BaseIsMergedAndOverridden) {
  const auto c = load_config(write("m.yaml", "base: base.yaml\nmodel:\n  name: RAST-9\n  anchors: 9\n"));
  EXPECT_EQ(c.model.architecture, Architecture::kRast);
  EXPECT_EQ(c.model.anchors, 9);
  EXPECT_EQ(c.train.batch_size, 70);
  EXPECT_EQ(c.model.head.at("ffn_dim"), 432);
}

TEST_F(ConfigFiles, ListedBasesMergeInTheirOrderUnderTheFilesOwnKeys) {
  // A model's config, then a recipe that holds for any model.
  write("model.yaml", "base: base.yaml\nmodel:\n  name: RAST-9\n  anchors: 9\ntrain:\n  epochs: 30\n");
  write("recipe.yaml", "model:\n  dropout: 0\ntrain:\n  epochs: 2\n  batch_size: 8\n  optimizer:\n    lr: 3.0e-4\n");
  const auto c = load_config(write("job.yaml", "base: [model.yaml, recipe.yaml]\ntrain:\n  batch_size: 6\n"));
  EXPECT_EQ(c.model.name, "RAST-9");
  EXPECT_EQ(c.model.anchors, 9);
  EXPECT_EQ(c.model.architecture, Architecture::kRast);  // model.yaml's own base
  EXPECT_DOUBLE_EQ(c.model.dropout, 0.0);                // only the recipe sets it
  EXPECT_EQ(c.train.epochs, 2);                          // the later base wins
  EXPECT_EQ(c.train.batch_size, 6);                      // the file's own keys win over both
  EXPECT_DOUBLE_EQ(c.train.optimizer.lr, 3.0e-4);
  EXPECT_DOUBLE_EQ(c.train.optimizer.beta1, 0.9);  // maps merge key by key
  const auto swapped = load_config(write("swapped.yaml", "base: [recipe.yaml, model.yaml]\n"));
  EXPECT_EQ(swapped.train.epochs, 30);
  EXPECT_EQ(swapped.train.batch_size, 70);  // model.yaml's base, merged with it after the recipe
  EXPECT_DOUBLE_EQ(swapped.model.dropout, 0.0);
  // Two bases may share a base of their own: no cycle. Each merges as a whole, its own bases included.
  const auto shared = load_config(write("shared.yaml", "base: [model.yaml, base.yaml]\n"));
  EXPECT_EQ(shared.model.anchors, 3);
  EXPECT_EQ(shared.model.name, "RAST-9");
  const auto e = error_of("m.yaml", "base: [model.yaml, missing.yaml]\n");
  EXPECT_NE(e.find("missing.yaml: no such config file (named as base: by"), std::string::npos) << e;
  EXPECT_NE(e.find("m.yaml)"), std::string::npos) << e;
  EXPECT_NE(
      error_of("loop.yaml", "base: [recipe.yaml, loop.yaml]\nmodel:\n  name: X\n").find("base files form a cycle"),
      std::string::npos);
}

TEST_F(ConfigFiles, UnknownKeyNamesFileKeyAndAllowed) {
  const auto e = error_of("u.yaml", "base: base.yaml\nmodel:\n  name: X\n  anchros: 9\n");
  EXPECT_NE(e.find("u.yaml: key 'model.anchros' is not a known key"), std::string::npos) << e;
  EXPECT_NE(e.find("anchors"), std::string::npos) << e;
}

TEST_F(ConfigFiles, WrongTypeAndImpossibleValues) {
  EXPECT_NE(error_of("t.yaml", "model:\n  name: X\n  anchors: three\n").find("key 'model.anchors' has the wrong type"),
            std::string::npos);
  EXPECT_NE(error_of("s.yaml", "model:\n  name: X\n  input_size: 400\n").find("a multiple of 32"), std::string::npos);
  EXPECT_NE(error_of("k.yaml", "model:\n  name: X\n  anchors: 0\n").find("k >= 1"), std::string::npos);
  EXPECT_NE(error_of("a.yaml", "model:\n  name: X\n  architecture: ragt4\n")
                .find("is not allowed: ragt2, ragt3, rast or rara"),
            std::string::npos);
  EXPECT_NE(error_of("h.yaml", "model:\n  name: X\n  architecture: rara\n  head:\n    ffn_dim: 4\n")
                .find("key 'model.head.ffn_dim' is not a known key"),
            std::string::npos);
  EXPECT_NE(error_of("n.yaml", "train:\n  epochs: 3\n").find("model.name"), std::string::npos);
  // RARA's SPPF adds its input to the fused map, which an even kernel would make a pixel smaller.
  EXPECT_NE(error_of("f.yaml", "model:\n  name: X\n  architecture: rara\n  head:\n    sppf_fuse_kernel: 4\n")
                .find("f.yaml: key 'model.head.sppf_fuse_kernel' must be odd"),
            std::string::npos)
      << error_of("f.yaml", "model:\n  name: X\n  architecture: rara\n  head:\n    sppf_fuse_kernel: 4\n");
  EXPECT_NE(error_of("w.yaml", "model:\n  name: X\n  head:\n    width: 250\n")
                .find("w.yaml: key 'model.head.width' must be a multiple of the 4 attention heads"),
            std::string::npos);
}

// `key:` with nothing under it, or `~`, is absent: the base's values stand, and a name must still be given.
TEST_F(ConfigFiles, AKeyWithNothingUnderItKeepsTheBase) {
  const auto c = load_config(write("e.yaml", "base: base.yaml\nmodel:\n  name: X\n  anchors:\ntrain:\n"));
  EXPECT_EQ(c.model.architecture, Architecture::kRast);
  EXPECT_EQ(c.model.anchors, 3);
  EXPECT_EQ(c.train.batch_size, 70);
  const auto tilde = load_config(write("t.yaml", "base: base.yaml\nmodel: {name: X, anchors: ~}\ntrain: ~\n"));
  EXPECT_EQ(tilde.model.anchors, 3);
  EXPECT_EQ(tilde.train.batch_size, 70);
  EXPECT_NE(error_of("n.yaml", "base: base.yaml\nmodel:\n  name:\n").find("n.yaml: key 'model.name' is missing"),
            std::string::npos)
      << error_of("n.yaml", "base: base.yaml\nmodel:\n  name:\n");
}

// YAML's .inf and .nan are numbers no key means, and a config written with them would not read back.
TEST_F(ConfigFiles, NumbersMustBeFinite) {
  EXPECT_NE(error_of("i.yaml", "model:\n  name: X\ntrain:\n  optimizer:\n    clip_grad_norm: .inf\n")
                .find("i.yaml: key 'train.optimizer.clip_grad_norm' is not a finite number"),
            std::string::npos);
  EXPECT_NE(error_of("n.yaml", "model:\n  name: X\ntrain:\n  optimizer:\n    lr: .nan\n")
                .find("n.yaml: key 'train.optimizer.lr' is not a finite number"),
            std::string::npos);
}

// A list or a mapping used as a key is refused naming the file, not with yaml-cpp's "bad conversion".
TEST_F(ConfigFiles, AKeyThatIsNotANameIsRefused) {
  const auto e = error_of("k.yaml", "model:\n  name: X\n  ? [a, b]\n  : 1\n");
  EXPECT_NE(e.find("k.yaml: a key under 'model' is not a name"), std::string::npos) << e;
}

TEST_F(ConfigFiles, LabelWeightsAreOffByDefaultAndChecked) {
  const auto plain = load_config(write("p.yaml", "base: base.yaml\nmodel:\n  name: X\n"));
  EXPECT_FALSE(plain.train.label_weights.enabled);
  const auto c = load_config(write(
      "w.yaml",
      "base: base.yaml\nmodel:\n  name: X\ntrain:\n  label_weights:\n    enabled: true\n    outer_weight: 0.5\n"));
  EXPECT_TRUE(c.train.label_weights.enabled);
  EXPECT_EQ(c.train.label_weights.outer_weight, 0.5);
  EXPECT_EQ(c.train.label_weights.centre_zone, 0.5);
  EXPECT_NE(error_of("z.yaml", "model:\n  name: X\ntrain:\n  label_weights:\n    outer_weight: 0\n")
                .find("key 'train.label_weights.outer_weight' is not allowed: in (0, 1]"),
            std::string::npos);
  EXPECT_NE(error_of("y.yaml", "model:\n  name: X\ntrain:\n  label_weights:\n    weight: 0.6\n")
                .find("key 'train.label_weights.weight' is not a known key"),
            std::string::npos);
}

TEST_F(ConfigFiles, TransformsAreTheAuthorsSevenByDefaultAndChecked) {
  const auto plain = load_config(write("p.yaml", "base: base.yaml\nmodel:\n  name: X\n"));
  EXPECT_EQ(plain.train.transforms, all_transforms());
  const auto c = load_config(
      write("t.yaml", "base: base.yaml\nmodel:\n  name: X\ntrain:\n  transforms: [noise, rot180, hflip]\n"));
  EXPECT_EQ(c.train.transforms,
            (std::vector<Transform>{Transform::gaussian_noise, Transform::rot180, Transform::hflip}));
  EXPECT_EQ(load_config(write("r.yaml", config_to_yaml(c))).train.transforms, c.train.transforms);
  const auto none = load_config(write("n.yaml", "base: base.yaml\nmodel:\n  name: X\ntrain:\n  transforms: []\n"));
  EXPECT_TRUE(none.train.transforms.empty());
  EXPECT_TRUE(load_config(write("nr.yaml", config_to_yaml(none))).train.transforms.empty());
  EXPECT_NE(error_of("u.yaml", "model:\n  name: X\ntrain:\n  transforms: [hflip, rot45]\n")
                .find("u.yaml: key 'train.transforms' holds 'rot45', which is not allowed: rot90, rot180, rot270, "
                      "hflip, vflip, pca or noise"),
            std::string::npos);
  EXPECT_NE(error_of("d.yaml", "model:\n  name: X\ntrain:\n  transforms: [hflip, vflip, hflip]\n")
                .find("d.yaml: key 'train.transforms' holds 'hflip' twice"),
            std::string::npos);
  EXPECT_NE(error_of("s.yaml", "model:\n  name: X\ntrain:\n  transforms: hflip\n")
                .find("s.yaml: key 'train.transforms' has the wrong type: expected a list"),
            std::string::npos);
}

TEST_F(ConfigFiles, InitFlipsAssignmentAverageAndPrecisionArePapersByDefaultAndChecked) {
  const auto plain = load_config(write("p.yaml", "base: base.yaml\nmodel:\n  name: X\n"));
  EXPECT_EQ(plain.train.ema_decay, 0);
  EXPECT_EQ(plain.train.precision, Precision::kFloat32);
  EXPECT_EQ(plain.train.fp32_epochs, 0);
  EXPECT_EQ(plain.model.init, Initialisation::kAuthors);
  EXPECT_FALSE(plain.model.flip_average);
  EXPECT_EQ(plain.train.assignment, LabelAssignment::kLast);
  EXPECT_EQ(plain.train.epoch_views, EpochViews::kAll);
  EXPECT_DOUBLE_EQ(plain.train.optimizer.beta2, 0.999);
  const auto c = load_config(write("a.yaml",
                                   "base: base.yaml\nmodel:\n  name: X\n  init: zero_residual\n  flip_average: true\n"
                                   "train:\n"
                                   "  ema_decay: 0.995\n  precision: bf16\n  fp32_epochs: 4\n  assignment: central\n"
                                   "  epoch_views: one\n"));
  EXPECT_EQ(c.train.epoch_views, EpochViews::kOne);
  EXPECT_EQ(c.train.assignment, LabelAssignment::kCentral);
  EXPECT_EQ(c.model.init, Initialisation::kZeroResidual);
  EXPECT_TRUE(c.model.flip_average);
  EXPECT_EQ(c.train.ema_decay, 0.995);
  EXPECT_EQ(c.train.precision, Precision::kBFloat16);
  EXPECT_EQ(c.train.fp32_epochs, 4);
  const auto again = load_config(write("r.yaml", config_to_yaml(c)));
  EXPECT_EQ(again.train.ema_decay, 0.995);
  EXPECT_EQ(again.train.precision, Precision::kBFloat16);
  EXPECT_EQ(again.train.fp32_epochs, 4);
  EXPECT_EQ(again.model.init, Initialisation::kZeroResidual);
  EXPECT_TRUE(again.model.flip_average);
  EXPECT_EQ(again.train.assignment, LabelAssignment::kCentral);
  EXPECT_EQ(again.train.epoch_views, EpochViews::kOne);
  const auto nearest =
      load_config(write("n.yaml", "base: base.yaml\nmodel:\n  name: X\ntrain:\n  assignment: nearest\n"));
  EXPECT_EQ(nearest.train.assignment, LabelAssignment::kNearest);
  EXPECT_EQ(load_config(write("nr.yaml", config_to_yaml(nearest))).train.assignment, LabelAssignment::kNearest);
  EXPECT_NE(error_of("j.yaml", "model:\n  name: X\ntrain:\n  assignment: first\n")
                .find("j.yaml: key 'train.assignment' is not allowed: last, central or nearest"),
            std::string::npos);
  EXPECT_NE(error_of("i.yaml", "model:\n  name: X\n  init: kaiming\n")
                .find("i.yaml: key 'model.init' is not allowed: pytorch, authors or zero_residual"),
            std::string::npos);
  EXPECT_NE(error_of("v.yaml", "model:\n  name: X\n  flip_average: 4\n").find("v.yaml: key 'model.flip_average'"),
            std::string::npos)
      << error_of("v.yaml", "model:\n  name: X\n  flip_average: 4\n");
  EXPECT_NE(error_of("g.yaml", "model:\n  name: X\ntrain:\n  fp32_epochs: -1\n")
                .find("g.yaml: key 'train.fp32_epochs' is not allowed: a number of epochs >= 0"),
            std::string::npos);
  EXPECT_NE(error_of("e.yaml", "model:\n  name: X\ntrain:\n  ema_decay: 1\n")
                .find("e.yaml: key 'train.ema_decay' is not allowed: in [0, 1) (0: no average)"),
            std::string::npos);
  EXPECT_NE(error_of("f.yaml", "model:\n  name: X\ntrain:\n  precision: fp64\n")
                .find("f.yaml: key 'train.precision' is not allowed: fp32, fp16, bf16 or int8"),
            std::string::npos);
  // int8 is a precision of inference only.
  EXPECT_NE(error_of("i.yaml", "model:\n  name: X\ntrain:\n  precision: int8\n")
                .find("i.yaml: key 'train.precision' is int8, an inference precision"),
            std::string::npos)
      << error_of("i.yaml", "model:\n  name: X\ntrain:\n  precision: int8\n");
}

TEST_F(ConfigFiles, AnInputSizeIsOneSideOrWidthAndHeight) {
  EXPECT_EQ(load_config(write("a.yaml", "model:\n  name: X\n  input_size: 192\n")).model.input_size, square_input(192));
  const Config wide = load_config(write("b.yaml", "model:\n  name: X\n  input_size: [256, 192]\n"));
  EXPECT_EQ(wide.model.input_size, (ImageSize{256, 192}));
  EXPECT_EQ(grid_size(wide.model), (ImageSize{8, 6}));
  // Written back in the form it is read in: a list for a non-square input, one number for a square.
  const std::string yaml = config_to_yaml(wide);
  EXPECT_NE(yaml.find("input_size: [256, 192]"), std::string::npos) << yaml;
  EXPECT_EQ(load_config(write("c.yaml", yaml)).model.input_size, (ImageSize{256, 192}));
  EXPECT_NE(config_to_yaml(load_config(write("d.yaml", "model:\n  name: X\n"))).find("input_size: 416\n"),
            std::string::npos);
  for (const char* bad : {"[256]", "[256, 192, 3]", "[256, 100]", "[32, 192]", "wide"}) {
    const std::string e = error_of("e.yaml", std::string("model:\n  name: X\n  input_size: ") + bad + "\n");
    EXPECT_NE(e.find("e.yaml: key 'model.input_size'"), std::string::npos) << bad << ": " << e;
    EXPECT_TRUE(e.find("is not allowed: a side N or a width x height") != std::string::npos ||
                e.find("has the wrong type: expected a side N or [width, height]") != std::string::npos)
        << bad << ": " << e;
  }
  // Progressive resizing keeps the model's shape.
  const std::string base = "model:\n  name: X\n  input_size: [256, 192]\ntrain:\n  progressive:\n    epochs: 1\n";
  EXPECT_EQ(config_from_yaml(base + "    input_size: [128, 96]\n", "p.yaml").train.progressive.input_size,
            (ImageSize{128, 96}));
  const std::string e = error_of("q.yaml", base + "    input_size: 128\n");
  EXPECT_NE(e.find("q.yaml: key 'train.progressive.input_size' is 128 px: the first epochs' size must have the shape "
                   "of model.input_size (256x192 px)"),
            std::string::npos)
      << e;
}

TEST(InputSize, NamesAndParsing) {
  EXPECT_EQ(input_size_name(square_input(416)), "416");
  EXPECT_EQ(input_size_name({256, 192}), "256x192");
  EXPECT_EQ(parse_input_size("416"), square_input(416));
  EXPECT_EQ(parse_input_size("256x192"), (ImageSize{256, 192}));
  EXPECT_EQ(parse_input_size("256X192"), (ImageSize{256, 192}));
  for (const char* bad : {"", "x", "256x", "x192", "256x192x3", "25 6", "-", "256,192", "1e3"})
    EXPECT_FALSE(parse_input_size(bad).has_value()) << bad;
  EXPECT_TRUE(valid_input_size({256, 192}));
  EXPECT_FALSE(valid_input_size({256, 200}));
  EXPECT_FALSE(valid_input_size({8192, 192}));
}

TEST_F(ConfigFiles, ProgressiveResizingIsOffByDefaultAndChecked) {
  const auto plain = load_config(write("p.yaml", "base: base.yaml\nmodel:\n  name: X\n"));
  EXPECT_EQ(plain.train.progressive.epochs, 0);
  EXPECT_EQ(plain.train.progressive.input_size, square_input(128));
  const auto c = load_config(write("q.yaml",
                                   "base: base.yaml\nmodel:\n  name: X\n  input_size: 192\ntrain:\n  progressive:\n"
                                   "    input_size: 96\n    epochs: 3\n"));
  EXPECT_EQ(c.train.progressive.input_size, square_input(96));
  EXPECT_EQ(c.train.progressive.epochs, 3);
  const auto again = load_config(write("r.yaml", config_to_yaml(c)));
  EXPECT_EQ(again.train.progressive.input_size, square_input(96));
  EXPECT_EQ(again.train.progressive.epochs, 3);
  // Not below the model's size: an error only when the option is on.
  const std::string same = "model:\n  name: X\n  input_size: 128\ntrain:\n  progressive:\n    input_size: 128\n";
  EXPECT_EQ(config_from_yaml(same, "s.yaml").train.progressive.epochs, 0);
  EXPECT_NE(error_of("t.yaml", same + "    epochs: 2\n")
                .find("t.yaml: key 'train.progressive.input_size' is 128 px: the first epochs' size must be below "
                      "model.input_size (128 px)"),
            std::string::npos)
      << error_of("t.yaml", same + "    epochs: 2\n");
  EXPECT_NE(error_of("u.yaml", "model:\n  name: X\ntrain:\n  progressive:\n    input_size: 100\n")
                .find("u.yaml: key 'train.progressive.input_size' is not allowed: a side N or a width x height"),
            std::string::npos);
  EXPECT_NE(error_of("v.yaml", "model:\n  name: X\ntrain:\n  progressive:\n    epochs: -1\n")
                .find("v.yaml: key 'train.progressive.epochs' is not allowed: a number of epochs >= 0 (0: off)"),
            std::string::npos);
}

TEST_F(ConfigFiles, ScheduleIsThePapersByDefaultAndChecked) {
  const auto plain = load_config(write("p.yaml", "base: base.yaml\nmodel:\n  name: X\n"));
  EXPECT_EQ(plain.train.schedule.decay, LrDecay::kConstant);
  EXPECT_EQ(plain.train.schedule.warmup_steps, 0);
  EXPECT_EQ(plain.train.optimizer.clip_grad_norm, 0);
  const auto c = load_config(write("s.yaml",
                                   "base: base.yaml\nmodel:\n  name: X\ntrain:\n  optimizer:\n    clip_grad_norm: 5\n"
                                   "  schedule:\n    decay: cosine\n    warmup_steps: 40\n    final_ratio: 0.05\n"));
  EXPECT_EQ(c.train.schedule.decay, LrDecay::kCosine);
  EXPECT_EQ(c.train.schedule.warmup_steps, 40);
  EXPECT_EQ(c.train.schedule.final_ratio, 0.05);
  EXPECT_EQ(c.train.optimizer.clip_grad_norm, 5);
  // The resolved config a run folder keeps reads back to the same schedule.
  const auto again = load_config(write("r.yaml", config_to_yaml(c)));
  EXPECT_EQ(again.train.schedule.decay, LrDecay::kCosine);
  EXPECT_EQ(again.train.schedule.warmup_steps, 40);
  EXPECT_EQ(again.train.schedule.final_ratio, 0.05);
  EXPECT_EQ(again.train.optimizer.clip_grad_norm, 5);
  EXPECT_NE(error_of("d.yaml", "model:\n  name: X\ntrain:\n  schedule:\n    decay: step\n")
                .find("key 'train.schedule.decay' is not allowed: constant, cosine or linear"),
            std::string::npos);
  EXPECT_NE(error_of("w.yaml", "model:\n  name: X\ntrain:\n  schedule:\n    warmup: 10\n")
                .find("key 'train.schedule.warmup' is not a known key"),
            std::string::npos);
}

TEST_F(ConfigFiles, MissingFilesAreNamed) {
  try {
    load_config((dir_ / "absent.yaml").string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.yaml: no such config file"), std::string::npos);
  }
  const auto e = error_of("b.yaml", "base: nowhere.yaml\nmodel:\n  name: X\n");
  EXPECT_NE(e.find("nowhere.yaml: no such config file (named as base: by"), std::string::npos) << e;
  // model.pretrained is read when a new run starts (which refuses a missing file), not when a config is: a run's
  // config.yaml names it long after the file may have gone.
  EXPECT_EQ(load_config(write("p.yaml", "model:\n  name: X\n  pretrained: /no/such.pt\n")).model.pretrained,
            "/no/such.pt");
}

// The writer walks the same schema as the reader: every key of every paper config, written and read back,
// gives the same YAML again, and the text names the config's own values.
TEST_F(ConfigFiles, EveryKeyRoundTripsThroughYaml) {
  for (const auto& entry : fs::directory_iterator(RAGRASP_TEST_DATA "/../../configs")) {
    if (entry.path().extension() != ".yaml") continue;
    const Config c = load_config(entry.path().string());
    const std::string yaml = config_to_yaml(c, "written by the test");
    const Config again = config_from_yaml(yaml, "again.yaml");
    EXPECT_EQ(config_to_yaml(again, "written by the test"), yaml) << entry.path();
    EXPECT_EQ(again.model.name, c.model.name);
    EXPECT_EQ(again.model.head, c.model.head);
    EXPECT_EQ(again.train.loss.neg, c.train.loss.neg);
    EXPECT_EQ(again.train.optimizer.eps, c.train.optimizer.eps);
    EXPECT_EQ(yaml.rfind("# written by the test\n", 0), 0u) << yaml;
  }
  Config odd = load_config(write("o.yaml",
                                 "base: base.yaml\nmodel:\n  name: \"A: #1\"\n  anchor_w: 0.1\n"
                                 "train:\n  lambda_neg: 3.0e-7\n  seed: 4000000000\n"));
  const Config again = config_from_yaml(config_to_yaml(odd), "again.yaml");
  EXPECT_EQ(again.model.name, "A: #1");
  EXPECT_EQ(again.model.anchor_w, 0.1);
  EXPECT_EQ(again.train.loss.neg, 3.0e-7);
  EXPECT_EQ(again.train.seed, 4000000000u);
  EXPECT_EQ(again.path, "again.yaml");
}

// docs/configuration.md is the reference of every key: each one the schema has is a row there.
TEST(ConfigReference, EveryKeyIsDocumented) {
  std::ifstream in(RAGRASP_TEST_DATA "/../../docs/configuration.md");
  ASSERT_TRUE(in) << "docs/configuration.md";
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<std::string> keys = config_keys();
  EXPECT_GE(keys.size(), 40u);
  for (const std::string& key : {"model.anchors", "model.head.width", "model.head.sppf_pooled", "train.optimizer.lr",
                                 "train.label_weights.enabled"})
    EXPECT_NE(std::find(keys.begin(), keys.end(), key), keys.end()) << key;
  for (const std::string& key : keys) EXPECT_NE(doc.find("| `" + key + "`"), std::string::npos) << key;
}

TEST_F(ConfigFiles, DuplicateKeysFoldersAndBadBasesAreErrors) {
  EXPECT_NE(error_of("d.yaml", "model:\n  name: X\n  anchors: 3\n  anchors: 9\n")
                .find("d.yaml: key 'model.anchors' appears twice"),
            std::string::npos);
  EXPECT_NE(error_of("t.yaml", "model:\n  name: X\ntrain:\n  epochs: 1\ntrain:\n  epochs: 2\n")
                .find("t.yaml: key 'train' appears twice"),
            std::string::npos);
  fs::create_directories(dir_ / "folder.yaml");
  EXPECT_NE(
      error_of("l.yaml", "base: folder.yaml\nmodel:\n  name: X\n").find("folder.yaml: a folder, not a config file"),
      std::string::npos);
  for (const char* bad : {"base: []\n", "base: [base.yaml, \"\"]\n", "base: {a: base.yaml}\n", "base: [[base.yaml]]\n"})
    EXPECT_NE(error_of("q.yaml", std::string(bad) + "model:\n  name: X\n")
                  .find("q.yaml: key 'base' must name a config file or a list of them"),
              std::string::npos)
        << bad;
  try {
    config_from_yaml("base: base.yaml\nmodel:\n  name: X\n", "text");
    FAIL() << "base in config text";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("text: key 'base' is only allowed in a config file"), std::string::npos);
  }
}

}  // namespace
}  // namespace ragrasp
