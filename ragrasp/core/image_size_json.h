#pragma once
// An image or input size in ragrasp's JSON files (dataset.json, ragrasp.json, results.json, the server's
// /model): one number for a square, else [width, height], as in a config.
#include <nlohmann/json.hpp>

#include <stdexcept>
#include <vector>

#include "ragrasp/core/image_size.h"

namespace ragrasp {

inline void to_json(nlohmann::json& j, const ImageSize& size) {
  j = size.square() ? nlohmann::json(size.width) : nlohmann::json::array({size.width, size.height});
}
inline void to_json(nlohmann::ordered_json& j, const ImageSize& size) {
  j = size.square() ? nlohmann::ordered_json(size.width) : nlohmann::ordered_json::array({size.width, size.height});
}

// Throws nlohmann::json::exception on a value of another type, std::invalid_argument on a list not of two.
template <typename Json>
void from_json(const Json& j, ImageSize& size) {
  if (!j.is_array()) {
    const int side = j.template get<int>();
    size = {side, side};
    return;
  }
  const auto sides = j.template get<std::vector<int>>();
  if (sides.size() != 2) throw std::invalid_argument("an input size is one number or [width, height]");
  size = {sides[0], sides[1]};
}

}  // namespace ragrasp
