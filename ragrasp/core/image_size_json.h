#pragma once
// An image or input size in ragrasp's JSON files (dataset.json, ragrasp.json, results.json, the server's
// /model): one number for a square, else [width, height], as in a config.
#include <nlohmann/json.hpp>

#include <vector>

#include "ragrasp/core/image_size.h"

namespace ragrasp {

template <typename Json>
void to_json(Json& j, const ImageSize& size) {
  j = size.square() ? Json(size.width) : Json::array({size.width, size.height});
}

// Throws nlohmann's json::exception on anything else (a type_error for a list not of two), as get<> does for
// any other mismatch, so that a reader catches one kind of error.
template <typename Json>
void from_json(const Json& j, ImageSize& size) {
  if (!j.is_array()) {
    const int side = j.template get<int>();
    size = {side, side};
    return;
  }
  const auto sides = j.template get<std::vector<int>>();
  if (sides.size() != 2)
    throw nlohmann::detail::type_error::create(302, "an input size is one number or [width, height]", &j);
  size = {sides[0], sides[1]};
}

}  // namespace ragrasp
