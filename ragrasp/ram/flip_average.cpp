#include "ragrasp/ram/flip_average.h"

#include <vector>

namespace ragrasp {

namespace {

constexpr int64_t kFields = 6;  // confidence, tx, ty, tw, th, ttheta
constexpr int64_t kTx = 1, kTy = 2, kTheta = 5;

std::vector<int64_t> flip_dims(bool horizontal, bool vertical) {
  std::vector<int64_t> dims;
  if (horizontal) dims.push_back(3);
  if (vertical) dims.push_back(2);
  return dims;
}

}  // namespace

torch::Tensor unflip_raw(const torch::Tensor& raw, int anchors, bool horizontal, bool vertical) {
  TORCH_CHECK(raw.dim() == 4 && raw.size(1) == kFields * anchors, "unflip_raw: expected [N, ", kFields * anchors,
              ", Hg, Wg], got ", raw.sizes());
  if (!horizontal && !vertical) return raw;
  auto fields =
      raw.flip(flip_dims(horizontal, vertical)).reshape({raw.size(0), anchors, kFields, raw.size(2), raw.size(3)});
  const bool mirrored = horizontal != vertical;  // one flip: θ -> 180° - θ
  if (mirrored) fields = fields.flip({1});
  torch::Tensor sign = torch::ones({kFields}, raw.options());
  if (horizontal) sign[kTx] = -1;
  if (vertical) sign[kTy] = -1;
  if (mirrored) sign[kTheta] = -1;
  return (fields * sign.view({1, 1, kFields, 1, 1})).reshape(raw.sizes());
}

torch::Tensor flip_averaged_raw(const std::function<torch::Tensor(const torch::Tensor&)>& forward,
                                const torch::Tensor& images, int anchors) {
  const int64_t n = images.size(0);
  const torch::Tensor raw = forward(torch::cat({images, images.flip({3}), images.flip({2}), images.flip({2, 3})}));
  return (raw.narrow(0, 0, n) + unflip_raw(raw.narrow(0, n, n), anchors, true, false) +
          unflip_raw(raw.narrow(0, 2 * n, n), anchors, false, true) +
          unflip_raw(raw.narrow(0, 3 * n, n), anchors, true, true)) /
         4.0;
}

}  // namespace ragrasp
