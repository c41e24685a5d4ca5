#pragma once
// Test-time flip averaging (docs/method.md §5.5), ragrasp's and not the paper's: the raw head output of an
// image averaged with those of its horizontal, vertical and double flips, each mapped back to the image's
// frame first. Four forward passes per image; the decoding and the metric are unchanged.
#include <torch/torch.h>

#include <functional>

namespace ragrasp {

// The raw output [N, 6k, Hg, Wg] of images flipped horizontally (along W) and/or vertically (along H),
// brought to the frame of the unflipped images (docs/method.md §3.1 and §3.3). A flip along W moves column j
// to Wg-1-j and cx to S-cx, so tx becomes -tx (1 - σ(t) = σ(-t)); a flip along H does the same for rows and
// ty. Either flip alone maps an angle θ to 180° - θ: anchor a to k-1-a and tθ to -tθ; both together leave θ
// unchanged (mod 180°). Confidence, tw and th keep their values. Exact when the input side is the grid times
// the stride, as every model input here is. Each mapping is its own inverse, and the two commute.
torch::Tensor unflip_raw(const torch::Tensor& raw, int anchors, bool horizontal, bool vertical);

// The four views of images [N, 3, H, W] as one batch [4N, 3, H, W]: as they are, flipped horizontally,
// vertically, and both.
torch::Tensor flip_views(const torch::Tensor& images);
// The raw outputs [4N, 6k, Hg, Wg] of flip_views(images), each brought to the images' frame, averaged: [N, ...].
// Every size but N is read from `raw_views`'s shape, none from N, so that a trace of it takes any batch.
torch::Tensor average_flip_views(const torch::Tensor& raw_views, int anchors);

// The mean, over the images and their three flips, of the raw outputs in the images' frame:
// average_flip_views(forward(flip_views(images))), `forward` a model in eval mode. Flipping the input flips the
// result: flip_averaged_raw(f, flip(x)) = unflip_raw(flip_averaged_raw(f, x)) for either flip, whatever f is.
torch::Tensor flip_averaged_raw(const std::function<torch::Tensor(const torch::Tensor&)>& forward,
                                const torch::Tensor& images, int anchors);

}  // namespace ragrasp
