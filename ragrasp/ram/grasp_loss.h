#pragma once
// The three-term loss of docs/method.md §4, as the authors' code computes it (means, not sums):
// L1 = BCE-with-logits over positive confidences, L2 = the same over negatives, L3 = squared error of the
// five offsets over positives (the mean over 5 elements per positive, each positive's errors times its
// target weight; with candidates, the nearest assignment, the errors against the closest of the anchor's
// labels, times that label's weight); loss = l1*L1 + l2*L2 + l3*L3. A positive's confidence target is its
// weight too (1 for plain labels). The raw tx..ttheta channels are compared with the encoded targets.
// targets may live on the CPU: they are moved to raw's device. The terms are at least float32.
#include <torch/torch.h>

#include "ragrasp/core/config.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

struct LossTerms {
  torch::Tensor total, pos, neg, reg;  // 0-dim; pos and reg are 0 when the batch has no positive
};

// The counts the means divide by. Data-parallel ranks pass the whole global batch's counts, so that their
// terms add up to the loss of the batch trained in one process.
struct LossCounts {
  double positives = 0, negatives = 0;
};

// The positive and negative anchors of `targets`.
LossCounts loss_counts(const AnchorTargets& targets);

// `counts`: what the means divide by (clamped to 1); null: the batch's own.
LossTerms grasp_loss(const torch::Tensor& raw, const AnchorTargets& targets, const LossWeights& weights,
                     const LossCounts* counts = nullptr);

}  // namespace ragrasp
