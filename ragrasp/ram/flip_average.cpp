#include "ragrasp/ram/flip_average.h"

#include <vector>

#include "ragrasp/core/config.h"

namespace ragrasp {

namespace {

constexpr int64_t kTx = 1, kTy = 2, kTheta = 5;  // of the kFieldsPerAnchor fields

std::vector<int64_t> flip_dims(bool horizontal, bool vertical) {
  std::vector<int64_t> dims;
  if (horizontal) dims.push_back(3);
  if (vertical) dims.push_back(2);
  return dims;
}

}  // namespace

torch::Tensor unflip_raw(const torch::Tensor& raw, int anchors, bool horizontal, bool vertical) {
  TORCH_CHECK(raw.dim() == 4 && raw.size(1) == kFieldsPerAnchor * anchors, "unflip_raw: expected [N, ",
              kFieldsPerAnchor * anchors, ", Hg, Wg], got ", raw.sizes());
  if (!horizontal && !vertical) return raw;
  // -1 for N: a traced graph must not hold the batch size it was traced with.
  const int64_t hg = raw.size(2), wg = raw.size(3);
  auto fields = raw.flip(flip_dims(horizontal, vertical)).reshape({-1, anchors, kFieldsPerAnchor, hg, wg});
  const bool mirrored = horizontal != vertical;  // one flip: θ -> 180° - θ
  if (mirrored) fields = fields.flip({1});
  torch::Tensor sign = torch::ones({kFieldsPerAnchor}, raw.options());
  if (horizontal) sign[kTx] = -1;
  if (vertical) sign[kTy] = -1;
  if (mirrored) sign[kTheta] = -1;
  return (fields * sign.view({1, 1, kFieldsPerAnchor, 1, 1})).reshape({-1, kFieldsPerAnchor * anchors, hg, wg});
}

torch::Tensor flip_views(const torch::Tensor& images) {
  return torch::cat({images, images.flip({3}), images.flip({2}), images.flip({2, 3})});
}

torch::Tensor average_flip_views(const torch::Tensor& raw_views, int anchors) {
  TORCH_CHECK(raw_views.dim() == 4, "average_flip_views: expected [4N, 6k, Hg, Wg], got ", raw_views.sizes());
  const auto views = raw_views.reshape({4, -1, raw_views.size(1), raw_views.size(2), raw_views.size(3)});
  return (views[0] + unflip_raw(views[1], anchors, true, false) + unflip_raw(views[2], anchors, false, true) +
          unflip_raw(views[3], anchors, true, true)) /
         4.0;
}

torch::Tensor flip_averaged_raw(const std::function<torch::Tensor(const torch::Tensor&)>& forward,
                                const torch::Tensor& images, int anchors) {
  return average_flip_views(forward(flip_views(images)), anchors);
}

}  // namespace ragrasp
