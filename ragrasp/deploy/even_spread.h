#pragma once
// A few items of a list, for calibration images and drawn examples: spread over the whole list rather than
// its first ones, which may all come from one object or one subset.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace ragrasp {

// `count` items of `items` evenly spaced, in their order, starting with the first: item i * size / n for
// i < n, n = min(count, size). All of them when there are fewer; none for a count below 1.
template <class T>
std::vector<T> spread_evenly(const std::vector<T>& items, int count) {
  std::vector<T> out;
  const std::size_t n = std::min<std::size_t>(items.size(), static_cast<std::size_t>(std::max(count, 0)));
  for (std::size_t i = 0; i < n; ++i) out.push_back(items[i * items.size() / n]);
  return out;
}

}  // namespace ragrasp
