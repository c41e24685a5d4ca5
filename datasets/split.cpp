#include "datasets/split.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ragrasp/core/files.h"

namespace ragrasp {

std::uint64_t uniform_below(std::mt19937_64& rng, std::uint64_t n) {
  if (n == 0) throw std::invalid_argument("uniform_below: n must be positive");
  // Reject the 2^64 mod n lowest outputs so that every residue is equally likely.
  const std::uint64_t threshold = (0 - n) % n;
  std::uint64_t r = rng();
  while (r < threshold) r = rng();
  return r % n;
}

void seeded_shuffle(std::vector<std::string>& items, std::mt19937_64& rng) {
  for (std::size_t i = items.size(); i > 1; --i) {
    const std::size_t j = static_cast<std::size_t>(uniform_below(rng, i));
    std::swap(items[i - 1], items[j]);
  }
}

std::vector<std::string> seeded_order(std::vector<std::string> names, std::uint64_t seed) {
  std::sort(names.begin(), names.end());
  std::mt19937_64 rng(seed);
  seeded_shuffle(names, rng);
  return names;
}

std::size_t share_count(double share, std::size_t n) {
  if (n <= 1) return 0;
  const auto count = static_cast<std::size_t>(std::llround(share * static_cast<double>(n)));
  return share > 0 ? std::clamp<std::size_t>(count, 1, n - 1) : count;
}

Split make_split(const std::map<std::string, std::vector<std::string>>& stems_by_subset, const SplitOptions& options) {
  if (!(options.validation_share >= 0 && options.validation_share < 1))
    throw std::invalid_argument(fmt::format("split: validation share {} is not in [0, 1)", options.validation_share));
  Split split;
  split.seed = options.seed;
  split.test_per_subset = options.test_per_subset;
  split.test_share = options.test_share;
  split.validation_share = options.validation_share;
  for (const auto& [subset, stems_in] : stems_by_subset) {
    std::vector<std::string> stems = stems_in;
    std::sort(stems.begin(), stems.end());
    if (std::adjacent_find(stems.begin(), stems.end()) != stems.end())
      throw std::invalid_argument(fmt::format("split: duplicate stem in subset {}", subset));
    SubsetSplit& out = split.subsets[subset];
    const bool train_only =
        std::find(options.train_only.begin(), options.train_only.end(), subset) != options.train_only.end();
    if (train_only) {
      out.train = std::move(stems);
      continue;
    }
    stems = seeded_order(std::move(stems), options.seed);
    const std::size_t n_test =
        options.test_share > 0
            ? std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(options.test_share * stems.size())))
            : options.test_per_subset;
    const std::size_t n_test_kept = std::min(n_test, stems.size());
    const std::size_t rest = stems.size() - n_test_kept;
    const std::size_t n_validation = share_count(options.validation_share, rest);
    const auto validation_end = stems.begin() + n_test_kept + n_validation;
    out.test.assign(stems.begin(), stems.begin() + n_test_kept);
    out.validation.assign(stems.begin() + n_test_kept, validation_end);
    out.train.assign(validation_end, stems.end());
    for (auto* list : {&out.test, &out.validation, &out.train}) std::sort(list->begin(), list->end());
  }
  return split;
}

void write_split(const std::string& path, const Split& split) {
  nlohmann::json j;
  const bool by_share = split.test_share > 0;
  j["seed"] = split.seed;
  if (by_share)
    j["test_share"] = split.test_share;
  else
    j["test_per_subset"] = split.test_per_subset;
  j["validation_share"] = split.validation_share;
  j["shuffle"] = fmt::format(
      "per subset: sorted stems, std::mt19937_64(seed), Fisher-Yates (ragrasp seeded_shuffle); the first {} are "
      "the test set, the next validation_share of the rest the validation set",
      by_share ? "round(test_share * n), at least one," : "test_per_subset");
  nlohmann::json subsets = nlohmann::json::object();
  for (const auto& [name, s] : split.subsets)
    subsets[name] = {{"train", s.train}, {"validation", s.validation}, {"test", s.test}};
  j["subsets"] = std::move(subsets);
  write_file_atomically(path, j.dump(1) + "\n");
}

Split read_split(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open the split file", path));
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    Split split;
    split.seed = j.at("seed").get<std::uint64_t>();
    split.test_share = j.value("test_share", 0.0);
    if (split.test_share <= 0) split.test_per_subset = j.at("test_per_subset").get<std::size_t>();
    split.validation_share = j.value("validation_share", 0.0);
    for (const auto& [name, share] :
         {std::pair{"test_share", split.test_share}, std::pair{"validation_share", split.validation_share}})
      if (!is_share(share))
        throw std::runtime_error(fmt::format("{}: '{}' is {}, not a share from 0 to 1", path, name, share));
    for (const auto& [name, s] : j.at("subsets").items()) {
      SubsetSplit& out = split.subsets[name];
      out.train = s.at("train").get<std::vector<std::string>>();
      if (s.contains("validation")) out.validation = s.at("validation").get<std::vector<std::string>>();
      out.test = s.at("test").get<std::vector<std::string>>();
      // An image in two lists would be trained on and scored, or chosen on and scored.
      std::map<std::string, const char*> list_of;
      for (const auto& [list, stems] :
           {std::pair{"train", &out.train}, std::pair{"validation", &out.validation}, std::pair{"test", &out.test}})
        for (const std::string& stem : *stems)
          if (const auto [it, fresh] = list_of.emplace(stem, list); !fresh)
            throw std::runtime_error(
                fmt::format("{}: subset {}: '{}' is listed in {} and in {}", path, name, stem, it->second, list));
    }
    return split;
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: not a split file: {}", path, e.what()));
  }
}

}  // namespace ragrasp
