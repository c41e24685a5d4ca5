#pragma once
// The seeded train/validation/test split (docs/method.md §2), written to a file so that a run can be
// repeated. Validation is a share of each subset's training part that chooses a run's checkpoint, so that the
// test images are looked at once, at the end. A split file without validation lists (an older two-way one)
// reads with empty ones.
// The shuffle is std::mt19937_64 (whose output the C++ standard fixes) driving a Fisher-Yates written
// here, with a rejection-sampled bounded integer: std::shuffle and std::uniform_int_distribution are
// implementation-defined, so they would give another split on another standard library.
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "datasets/nbmod_subsets.h"

namespace ragrasp {

struct SubsetSplit {
  std::vector<std::string> train, validation, test;  // stems, disjoint, each list sorted
};

// The defaults of a split: its seed, the test images of each subset, and the share of a subset's non-test
// images held out as validation.
inline constexpr std::uint64_t kDefaultSplitSeed = 42;
inline constexpr std::size_t kDefaultTestPerSubset = 500;
inline constexpr double kDefaultValidationShare = 0.05;

struct Split {
  std::uint64_t seed = kDefaultSplitSeed;
  std::size_t test_per_subset = kDefaultTestPerSubset;
  double test_share = 0;                       // > 0: the test images were this share instead (SplitOptions)
  double validation_share = 0;                 // of each subset's non-test images; 0: a two-way split
  std::map<std::string, SubsetSplit> subsets;  // by subset folder name
};

struct SplitOptions {
  std::uint64_t seed = kDefaultSplitSeed;
  std::size_t test_per_subset = kDefaultTestPerSubset;
  double test_share = 0;  // > 0: round(test_share * n) test images per subset instead (at least one)
  double validation_share = kDefaultValidationShare;  // of the rest: share_count(validation_share, rest)
  // Subsets whose images all go to training: MOS is not part of the paper's test sets.
  std::vector<std::string> train_only = {kMultiObjectFolder};
};

// A uniform integer in [0, n), n > 0, without modulo bias; the same on every conforming compiler.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n);
// Fisher-Yates from the last element down, j = uniform_below(rng, i + 1).
void seeded_shuffle(std::vector<std::string>& items, std::mt19937_64& rng);
// `names` sorted, then seeded_shuffle'd with a fresh std::mt19937_64(seed): an order that depends only on the
// set of names and the seed.
std::vector<std::string> seeded_order(std::vector<std::string> names, std::uint64_t seed);
// Whether `share` is a share of a set's images as splits take them: in [0, 1) (NaN is not).
inline bool is_share(double share) { return share >= 0 && share < 1; }
// How many of n items a share takes: round(share * n), at least one when share > 0 and n > 1, never all of
// them (none when n <= 1).
std::size_t share_count(double share, std::size_t n);

// For each subset: put its stems in seeded_order (so one subset's split does not depend on which others are
// present), take the first min(test_per_subset, n) as test (or with test_share, that share), the next
// share_count(validation_share, rest) as validation, the rest as train; train_only subsets have no test or
// validation. The test lists do not depend on validation_share. Throws std::invalid_argument on a duplicate
// stem within a subset or a validation_share outside [0, 1).
Split make_split(const std::map<std::string, std::vector<std::string>>& stems_by_subset,
                 const SplitOptions& options = {});

// JSON: {"seed", "test_per_subset" or (when it chose the test images) "test_share", "validation_share",
//        "shuffle", "subsets": {name: {"train": [...], "validation": [...], "test": [...]}}}.
// Written atomically (temporary file, then rename). A file without test_share reads with 0.
void write_split(const std::string& path, const Split& split);
// Throws std::runtime_error naming the file and the problem.
Split read_split(const std::string& path);

}  // namespace ragrasp
