#pragma once
// Where `ragrasp train --data DIR` finds its prepared set: DIR itself when it is one (dataset.json), a
// raw NBMOD tree (img/ and label/) prepared once into DIR/prepared-<size> and reused after, or, without
// --data, the built-in default: synthetic NBMOD scenes rendered straight into data/synthetic/prepared-<size>
// (datasets/synthetic_set.h; `ragrasp synth` writes them as a raw tree).
#include <cstddef>
#include <iosfwd>
#include <string>

#include "ragrasp/core/image_size.h"

namespace ragrasp {

struct SyntheticDefault {
  std::string root = "data/synthetic";
  // The main job's scenes: three cluttered ones for each plain one, since the plain scenes are learnt
  // first (SSS reaches 99-100 % long before NSS; experiments/results/main-job-recipes/), and enough of them
  // that two epochs learn what seven epochs of 40 % as many scenes did, in 0.71 of the steps
  // (experiments/results/more-scenes/).
  int sss_images = 1300;
  int nss_images = 3900;
  std::size_t test_per_subset = 100;  // of each subset; 5 % of the rest validate, the others train
  unsigned seed = 42;
};

// Returns the prepared set's folder; prepares (and generates) it first when needed, telling `log` what it
// did. Throws std::runtime_error when DIR is neither kind, or when a prepared DIR has another input size.
std::string resolve_training_data(const std::string& data, ImageSize input_size, std::ostream& log,
                                  const SyntheticDefault& synthetic = {});

}  // namespace ragrasp
