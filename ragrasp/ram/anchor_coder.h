#pragma once
// The Rotation Anchor Mechanism (docs/method.md §3): matching labels to (cell, anchor) pairs, encoding them
// as regression targets, and decoding the head's raw output into grasps.
#include <torch/torch.h>

#include <vector>

#include "ragrasp/core/config.h"
#include "ragrasp/core/grasp.h"

namespace ragrasp {

// The anchors of a model (docs/method.md §3); the defaults are RAGT-3/3's at 416 px on NBMOD.
struct AnchorConfig {
  int anchors = ModelConfig{}.anchors;  // k; anchor a covers angles [a*180/k, (a+1)*180/k) degrees
  double anchor_w = kNbmodAnchorW;      // the same w and h for every anchor, in input pixels
  double anchor_h = kNbmodAnchorH;
  int stride = stride_of(Architecture::kRagt3);
  ImageSize input_size = ModelConfig{}.input_size;
  LabelAssignment assignment = LabelAssignment::kLast;  // training targets only

  double bin_deg() const { return 180.0 / anchors; }
  int grid_width() const { return input_size.width / stride; }
  int grid_height() const { return input_size.height / stride; }
};

// The anchors a config describes (its anchor count, size, stride and input size). A checkpoint records the
// size it was trained with: ragrasp/io/checkpoint.h has anchors_of_weights for that.
AnchorConfig anchor_config_of(const ModelConfig& model);

// Training targets of a batch, from each image's labels in model-input space.
struct AnchorTargets {
  torch::Tensor positive;  // [N, k, Hg, Wg] bool: the anchor holds a label
  torch::Tensor offsets;   // [N, k, 5, Hg, Wg] float: tx, ty, tw, th, ttheta where positive, 0 elsewhere
  torch::Tensor weight;    // [N, k, Hg, Wg] float: the label's weight where positive (1 for plain labels)
  // Every label of each anchor, for the nearest assignment (undefined for the others): M is the most labels
  // one anchor of the batch holds; slot m of an anchor is used when m < its count of labels.
  torch::Tensor candidates;        // [N, k, M, 5, Hg, Wg] float: tx, ty, tw, th, ttheta of each label
  torch::Tensor candidate_weight;  // [N, k, M, Hg, Wg] float: each label's weight
  torch::Tensor candidate_valid;   // [N, k, M, Hg, Wg] bool: the slot holds a label
};

// Encodes labels (theta in radians, wrapped into [0, pi) first) as CPU tensors. Labels whose centre lies
// outside [0, width] x [0, height] of the input are skipped; a centre on the right or bottom edge, or an angle
// that rounds to 180 degrees, is clamped into the last cell or bin. Of the labels that fall on the same (cell, anchor),
// the anchor keeps the one `config.assignment` says (the central one for the nearest assignment, which also lists them
// all in `candidates`, in file order, and gives the anchor the largest of their weights). An angle within 1e-9 degrees
// of a bin edge lies on the edge (so pi/3 is in bin 1 at k = 3). Fractions inside a cell or bin are capped at 1 - 1e-6,
// so the logit targets stay within +-ln(1e6). `weights`, when given, holds one weight per label per image (weighted
// grasp labels); else all are 1. Throws on a kept label with a negative or non-finite w, h, theta.
AnchorTargets encode_targets(const std::vector<std::vector<Grasp>>& labels, const AnchorConfig& config,
                             const std::vector<std::vector<float>>* weights = nullptr);

// Decodes raw head output [N, 6k, Hg, Wg] into [N, Hg*Wg*k, 6] rows (confidence, cx, cy, w, h, theta_deg);
// row (i*Wg + j)*k + a is anchor a of cell (i, j). Differentiable and traceable.
torch::Tensor decode(const torch::Tensor& raw, const AnchorConfig& config);

struct Detection {
  double confidence = 0;
  Grasp grasp;  // model-input pixels, theta in radians [0, pi)
  // The row of the decoded tensor it came from ((i*Wg + j)*k + a: which anchor box); -1 when from none.
  int64_t row = -1;
};

// The most confident rows of one image's decoded [M, 6] tensor: the top_k best (top_k > 0), or all with
// confidence >= threshold (top_k == 0), most confident first.
std::vector<Detection> select_detections(const torch::Tensor& decoded, int top_k, double threshold = 0.0);

}  // namespace ragrasp
