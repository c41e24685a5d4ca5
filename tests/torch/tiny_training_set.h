#pragma once
// A tiny prepared set for the training tests: a few synthetic NBMOD scenes, generated and prepared once
// per test process into a temporary folder (removed at exit).
#include <unistd.h>

#include <filesystem>
#include <string>

#include "datasets/prepare.h"
#include "datasets/synth_scenes.h"

namespace ragrasp::testing {

inline constexpr int kTinyInput = 64;

class TinyTrainingSet {
 public:
  // 6 + 6 scenes at 64 px; 2 test images per subset, 4 training images per subset.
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
    synth.sss = synth.nss = 6;
    generate_synthetic_nbmod(root + "/raw", synth);
    PrepareOptions options;
    options.input_size = kTinyInput;
    options.test_per_subset = 2;
    prepared = root + "/prepared";
    prepare_dataset(root + "/raw", prepared, options);
  }
};

}  // namespace ragrasp::testing
