#pragma once
// K-fold cross-validation, the protocol of the Cornell and Jacquard benchmarks: every image is in the test
// fold of exactly one of K runs. Image-wise folds shuffle the images (seeded); object-wise folds keep all the
// images of one object in one fold, so that a model is never tested on an object it was trained on. Each
// run then takes a seeded share of its training part as validation, which picks its checkpoint: the test fold
// is never looked at before the end.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ragrasp/core/choices.h"

namespace ragrasp {

enum class FoldSplit { kImage, kObject };
constexpr std::array<Choice<FoldSplit>, 2> choice_names(FoldSplit) {
  return {{{FoldSplit::kImage, "image"}, {FoldSplit::kObject, "object"}}};
}

// The fold (0 to k - 1) of each image. `images` names each image uniquely; `objects` says which object each
// shows (object-wise folds only; an empty name is an object of its own). Image-wise: the images in
// seeded_order (datasets/split.h), dealt round-robin. Object-wise: the objects in seeded_order, each given to
// the fold with the fewest images so far (the first of equals). Throws std::invalid_argument when k < 2, when
// there are fewer images (or objects) than folds, or when two images have the same name.
std::vector<int> assign_folds(const std::vector<std::string>& images, const std::vector<std::string>& objects, int k,
                              FoldSplit split, std::uint64_t seed);

// The positions in `images` of a seeded share of them: the first share_count(share, n) of the names in
// seeded_order (datasets/split.h), returned sorted.
std::vector<std::size_t> pick_share(const std::vector<std::string>& images, double share, std::uint64_t seed);

}  // namespace ragrasp
