#pragma once
// The representation study of `ragrasp similarity`: cosine similarities of flattened layer features, and
// a folder's images ranked against a query.
#include <cstddef>
#include <string>
#include <vector>

namespace ragrasp {

struct Similarity {
  std::size_t index = 0;  // into the candidate images
  double cosine = 0;
};

// a.b / (|a| |b|), summed in double; 0 when either vector is all zero. Throws std::invalid_argument when
// the lengths differ.
double cosine_similarity(const std::vector<float>& a, const std::vector<float>& b);

// Most similar first; equal scores keep index order.
std::vector<Similarity> rank_by_similarity(std::vector<Similarity> scores);

extern const char* const kSimilarityCsvHeader;  // "query,rank,image,cosine"

// One query's ranking as CSV rows (rank 1: the most similar), `names[s.index]` naming each image.
std::string similarity_csv_rows(const std::string& query, const std::vector<Similarity>& ranked,
                                const std::vector<std::string>& names);

}  // namespace ragrasp
