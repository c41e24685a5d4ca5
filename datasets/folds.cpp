#include "datasets/folds.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <numeric>
#include <stdexcept>

#include "datasets/split.h"

namespace ragrasp {

std::vector<int> assign_folds(const std::vector<std::string>& images, const std::vector<std::string>& objects, int k,
                              FoldSplit split, std::uint64_t seed) {
  if (k < 2) throw std::invalid_argument(fmt::format("folds: {} folds (at least 2)", k));
  if (split == FoldSplit::kObject && objects.size() != images.size())
    throw std::invalid_argument(fmt::format("folds: {} objects for {} images", objects.size(), images.size()));
  std::map<std::string, std::size_t> position;
  for (std::size_t i = 0; i < images.size(); ++i)
    if (!position.emplace(images[i], i).second)
      throw std::invalid_argument(fmt::format("folds: image '{}' named twice", images[i]));
  std::vector<int> fold(images.size(), -1);
  if (split == FoldSplit::kImage) {
    if (images.size() < static_cast<std::size_t>(k))
      throw std::invalid_argument(fmt::format("folds: {} images for {} folds", images.size(), k));
    const std::vector<std::string> order = seeded_order(images, seed);
    for (std::size_t i = 0; i < order.size(); ++i) fold[position.at(order[i])] = static_cast<int>(i % k);
    return fold;
  }
  // An image without an object name is an object of its own.
  std::map<std::string, std::vector<std::size_t>> by_object;
  for (std::size_t i = 0; i < images.size(); ++i)
    by_object[objects[i].empty() ? "image:" + images[i] : "object:" + objects[i]].push_back(i);
  if (by_object.size() < static_cast<std::size_t>(k))
    throw std::invalid_argument(fmt::format(
        "folds: {} objects for {} object-wise folds (give fewer folds, or --split image)", by_object.size(), k));
  std::vector<std::string> names;
  for (const auto& [name, members] : by_object) names.push_back(name);
  std::vector<std::size_t> sizes(static_cast<std::size_t>(k), 0);
  for (const std::string& name : seeded_order(names, seed)) {
    const auto smallest = static_cast<int>(std::min_element(sizes.begin(), sizes.end()) - sizes.begin());
    for (std::size_t i : by_object.at(name)) fold[i] = smallest;
    sizes[static_cast<std::size_t>(smallest)] += by_object.at(name).size();
  }
  return fold;
}

std::vector<std::size_t> pick_share(const std::vector<std::string>& images, double share, std::uint64_t seed) {
  if (!is_share(share)) throw std::invalid_argument(fmt::format("a share of {} (allowed: [0, 1))", share));
  const std::size_t n = images.size();
  const std::size_t count = share_count(share, n);
  std::map<std::string, std::size_t> position;
  for (std::size_t i = 0; i < n; ++i) position.emplace(images[i], i);
  const std::vector<std::string> order = seeded_order(images, seed);
  std::vector<std::size_t> picked;
  for (std::size_t i = 0; i < count; ++i) picked.push_back(position.at(order[i]));
  std::sort(picked.begin(), picked.end());
  return picked;
}

}  // namespace ragrasp
