#pragma once
// A tiny prepared set for the training tests: a few synthetic NBMOD scenes, generated and prepared once
// per test process into a temporary folder (removed at exit).
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "datasets/prepare.h"
#include "datasets/synth_scenes.h"

namespace ragrasp::testing {

inline constexpr int kTinyInput = 64;

class TinyTrainingSet {
 public:
  // 7 + 7 scenes at 64 px; per subset 2 test images, 1 validation image (the default 5 %, at least one) and 4
  // training images.
  static const TinyTrainingSet& get() {
    static const TinyTrainingSet set;
    return set;
  }
  std::string root;      // the temporary folder
  std::string prepared;  // the prepared set inside it

  ~TinyTrainingSet() { std::filesystem::remove_all(root); }

 private:
  TinyTrainingSet() {
    root = (std::filesystem::temp_directory_path() / ("ragrasp-train-test-" + std::to_string(getpid()))).string();
    std::filesystem::remove_all(root);
    SynthOptions synth;
    synth.seed = 7;
    synth.sss = synth.nss = 7;
    generate_synthetic_nbmod(root + "/raw", synth);
    PrepareOptions options;
    options.input_size = square_input(kTinyInput);
    options.test_per_subset = 2;
    prepared = root + "/prepared";
    prepare_dataset(root + "/raw", prepared, options);
  }
};

// RAGT-3/3 with a slim head (the backbone is the real MobileViT-S), so that steps and checkpoints are quick;
// one view per image and epoch (not the paper configs' eight), so that an epoch is a few steps.
// `model_keys`: more lines of the model section, e.g. "  init: zero_residual\n".
inline std::string tiny_config(const std::string& dir, int epochs, const std::string& model_keys = "") {
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/tiny.yaml";
  std::ofstream(path) << "base: "
                      << std::filesystem::absolute(RAGRASP_TEST_DATA "/../../configs/ragt-3-3.yaml").string() << "\n"
                      << "model:\n  name: TINY-RAGT/3\n  input_size: " << kTinyInput << "\n"
                      << model_keys
                      << "  head:\n    downsample1_hidden: 32\n    downsample1_out: 32\n    convset1_out: 32\n"
                      << "    downsample2_hidden: 32\n    downsample2_out: 32\n    width: 32\n    ffn_dim: 64\n"
                      << "train:\n  batch_size: 4\n  epochs: " << epochs << "\n  seed: 5\n  epoch_views: one\n";
  return path;
}

}  // namespace ragrasp::testing
