#include "models/stride16_trunk.h"

namespace ragrasp::models {

namespace F = torch::nn::functional;

torch::Tensor upsample_concat(const BackboneFeatures& f) {
  auto up = F::interpolate(f.s32, F::InterpolateFuncOptions()
                                      .size(std::vector<int64_t>{f.s16.size(2), f.s16.size(3)})
                                      .mode(torch::kBilinear)
                                      .align_corners(false));
  return torch::cat({up, f.s16}, 1);
}

ConvSet stride16_convset(int64_t blocks) {
  return ConvSet(ConvSetOptions(kTrunkChannels, kTrunkChannels).blocks(blocks).final_conv(false));
}

}  // namespace ragrasp::models
