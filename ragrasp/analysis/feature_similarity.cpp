#include "ragrasp/analysis/feature_similarity.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ragrasp {

const char* const kSimilarityCsvHeader = "query,rank,image,cosine";

double cosine_similarity(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size())
    throw std::invalid_argument(fmt::format("cosine_similarity: {} and {} values", a.size(), b.size()));
  double dot = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    dot += static_cast<double>(a[i]) * b[i];
    aa += static_cast<double>(a[i]) * a[i];
    bb += static_cast<double>(b[i]) * b[i];
  }
  return aa > 0 && bb > 0 ? dot / std::sqrt(aa * bb) : 0.0;
}

std::vector<Similarity> rank_by_similarity(std::vector<Similarity> scores) {
  std::stable_sort(scores.begin(), scores.end(),
                   [](const Similarity& x, const Similarity& y) { return x.cosine > y.cosine; });
  return scores;
}

namespace {

// A CSV field, quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::string similarity_csv_rows(const std::string& query, const std::vector<Similarity>& ranked,
                                const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t r = 0; r < ranked.size(); ++r)
    out += fmt::format("{},{},{},{:.6f}\n", csv_field(query), r + 1, csv_field(names.at(ranked[r].index)),
                       ranked[r].cosine);
  return out;
}

}  // namespace ragrasp
