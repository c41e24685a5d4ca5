#pragma once
// The seeded train/test split (docs/method.md §2), written to a file so that a run can be repeated.
// The shuffle is std::mt19937_64 (whose output the C++ standard fixes) driving a Fisher-Yates written
// here, with a rejection-sampled bounded integer: std::shuffle and std::uniform_int_distribution are
// implementation-defined, so they would give another split on another standard library.
#include <cstdint>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace ragrasp {

struct SubsetSplit {
  std::vector<std::string> train, test;  // stems, each list sorted
};

struct Split {
  std::uint64_t seed = 42;
  std::size_t test_per_subset = 500;
  std::map<std::string, SubsetSplit> subsets;  // by subset folder name
};

struct SplitOptions {
  std::uint64_t seed = 42;
  std::size_t test_per_subset = 500;
  double test_share = 0;  // > 0: round(test_share * n) test images per subset instead (at least one)
  // Subsets whose images all go to training: MOS is not part of the paper's test sets.
  std::vector<std::string> train_only = {"multi-object"};
};

// A uniform integer in [0, n), n > 0, without modulo bias; the same on every conforming compiler.
std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n);
// Fisher-Yates from the last element down, j = uniform_below(rng, i + 1).
void seeded_shuffle(std::vector<std::string>& items, std::mt19937_64& rng);

// For each subset: sort its stems, shuffle them with a fresh std::mt19937_64(seed) (so one subset's split
// does not depend on which others are present), take the first min(test_per_subset, n) as test, the rest as
// train (or with test_share, that share). Throws std::invalid_argument on a duplicate stem within a subset.
Split make_split(const std::map<std::string, std::vector<std::string>>& stems_by_subset,
                 const SplitOptions& options = {});

// JSON: {"seed", "test_per_subset", "shuffle", "subsets": {name: {"train": [...], "test": [...]}}}.
// Written atomically (temporary file, then rename).
void write_split(const std::string& path, const Split& split);
// Throws std::runtime_error naming the file and the problem.
Split read_split(const std::string& path);

}  // namespace ragrasp
