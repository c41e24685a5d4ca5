#pragma once
// The trunk that RAST and RARA share: the stride-32 feature upsampled bilinearly x2, concatenated after
// it with the stride-16 feature (160 + 128 = 288 channels), then ConvSet (5 x ResBlock(288, 144)).
#include "models/conv_set.h"
#include "models/mobilevit_backbone.h"

namespace ragrasp::models {

constexpr int64_t kTrunkChannels = MobileViTBackboneImpl::kChannelsS32 + MobileViTBackboneImpl::kChannelsS16;

// Upsamples s32 to s16's size and concatenates [s32 up, s16].
torch::Tensor upsample_concat(const BackboneFeatures& features);

// ConvSet of the stride-16 heads: kTrunkChannels wide, no final conv.
ConvSet stride16_convset(int64_t blocks = 5);

}  // namespace ragrasp::models
