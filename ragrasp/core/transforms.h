#pragma once
// The authors' seven augmentations (docs/method.md §2), by name: what a config's train.transforms lists and
// what datasets/augment.h applies.
#include <array>
#include <vector>

#include "ragrasp/core/choices.h"

namespace ragrasp {

enum class Transform { rot90, rot180, rot270, hflip, vflip, pca_lighting, gaussian_noise };
// The names are also the file-name suffixes of augment_offline.
constexpr std::array<Choice<Transform>, 7> choice_names(Transform) {
  return {{{Transform::rot90, "rot90"},
           {Transform::rot180, "rot180"},
           {Transform::rot270, "rot270"},
           {Transform::hflip, "hflip"},
           {Transform::vflip, "vflip"},
           {Transform::pca_lighting, "pca"},
           {Transform::gaussian_noise, "noise"}}};
}

// The authors' seven, in the order above.
inline const std::vector<Transform>& all_transforms() {
  static const std::vector<Transform> all = {Transform::rot90,         Transform::rot180, Transform::rot270,
                                             Transform::hflip,         Transform::vflip,  Transform::pca_lighting,
                                             Transform::gaussian_noise};
  return all;
}

}  // namespace ragrasp
