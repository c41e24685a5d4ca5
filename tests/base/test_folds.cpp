// K-fold cross-validation splits: every image in exactly one test fold, object-wise folds never split an
// object, the same folds for the same seed, and a seeded validation share.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "datasets/folds.h"

namespace ragrasp {
namespace {

std::vector<std::string> names(int n) {
  std::vector<std::string> out;
  for (int i = 0; i < n; ++i) out.push_back("img" + std::to_string(i));
  return out;
}

TEST(Folds, ImageWiseFoldsPartitionTheImagesEvenly) {
  const std::vector<std::string> images = names(23);
  const std::vector<int> fold = assign_folds(images, {}, 5, FoldSplit::kImage, 42);
  ASSERT_EQ(fold.size(), images.size());
  std::map<int, int> sizes;
  for (int f : fold) {
    ASSERT_GE(f, 0);
    ASSERT_LT(f, 5);
    ++sizes[f];
  }
  EXPECT_EQ(sizes.size(), 5u);
  for (const auto& [f, n] : sizes) EXPECT_TRUE(n == 4 || n == 5) << f << ": " << n;
  EXPECT_EQ(assign_folds(images, {}, 5, FoldSplit::kImage, 42), fold);  // a function of the seed
  EXPECT_NE(assign_folds(images, {}, 5, FoldSplit::kImage, 7), fold);
  // The order the images come in does not matter: each keeps its fold.
  std::vector<std::string> reversed(images.rbegin(), images.rend());
  const std::vector<int> again = assign_folds(reversed, {}, 5, FoldSplit::kImage, 42);
  for (std::size_t i = 0; i < images.size(); ++i) EXPECT_EQ(again[images.size() - 1 - i], fold[i]);
}

TEST(Folds, ObjectWiseFoldsNeverSplitAnObject) {
  std::vector<std::string> images, objects;
  for (int o = 0; o < 9; ++o)
    for (int v = 0; v <= o % 3; ++v)
      images.push_back("o" + std::to_string(o) + "v" + std::to_string(v)), objects.push_back("obj" + std::to_string(o));
  images.push_back("lonely"), objects.push_back("");  // an object of its own
  const std::vector<int> fold = assign_folds(images, objects, 3, FoldSplit::kObject, 42);
  std::map<std::string, std::set<int>> folds_of;
  std::map<int, int> sizes;
  for (std::size_t i = 0; i < images.size(); ++i) folds_of[objects[i]].insert(fold[i]), ++sizes[fold[i]];
  for (const auto& [object, folds] : folds_of) EXPECT_EQ(folds.size(), 1u) << object;
  EXPECT_EQ(sizes.size(), 3u);
  for (const auto& [f, n] : sizes) EXPECT_GE(n, 5) << f;  // 19 images, balanced by the greedy fill
  EXPECT_THROW(assign_folds(images, objects, 11, FoldSplit::kObject, 42), std::invalid_argument);  // 10 objects
  EXPECT_THROW(assign_folds(images, objects, 1, FoldSplit::kObject, 42), std::invalid_argument);
  EXPECT_THROW(assign_folds({"a", "a"}, {}, 2, FoldSplit::kImage, 42), std::invalid_argument);
}

TEST(Folds, ValidationShareIsSeededAndNeverEverything) {
  const std::vector<std::string> images = names(40);
  const std::vector<std::size_t> picked = pick_share(images, 0.1, 42);
  ASSERT_EQ(picked.size(), 4u);
  EXPECT_TRUE(std::is_sorted(picked.begin(), picked.end()));
  EXPECT_EQ(pick_share(images, 0.1, 42), picked);
  EXPECT_NE(pick_share(images, 0.1, 3), picked);
  EXPECT_EQ(pick_share(names(3), 0.05, 42).size(), 1u);  // at least one
  EXPECT_EQ(pick_share(names(2), 0.9, 42).size(), 1u);   // never all
  EXPECT_TRUE(pick_share(names(1), 0.5, 42).empty());
  EXPECT_TRUE(pick_share(images, 0, 42).empty());
  EXPECT_THROW(pick_share(images, 1.0, 42), std::invalid_argument);
}

}  // namespace
}  // namespace ragrasp
