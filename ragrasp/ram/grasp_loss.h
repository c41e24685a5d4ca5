#pragma once
// The three-term loss of docs/method.md §4, as the authors' code computes it (means, not sums):
// L1 = BCE-with-logits over positive confidences, L2 = the same over negatives, L3 = squared error of the
// five offsets over positives (the mean over 5 elements per positive, each positive's errors times its
// target weight; with candidates, the nearest assignment, the errors against the closest of the anchor's
// labels, times that label's weight); loss = l1*L1 + l2*L2 + l3*L3. A positive's confidence target is its
// weight too (1 for plain labels). The raw tx..ttheta channels are compared with the encoded targets.
// With lambda_rank > 0 a fourth term, ragrasp's (docs/method.md §4.4): L4 = the mean, over the images with a
// positive, of -log(sum over positives of exp(c) / sum over all the image's anchors of exp(c)), c the confidence
// logits: the cross-entropy of "the most confident anchor is a positive", the metric's top-1 pick. It is >= 0,
// 0 only when the negatives' logits are -inf, and its gradient falls mostly on the most confident negatives.
// targets may live on the CPU: they are moved to raw's device. The terms are at least float32.
#include <torch/torch.h>

#include "ragrasp/core/config.h"
#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

struct LossTerms {
  torch::Tensor total, pos, neg, reg, rank;  // 0-dim; pos, reg and rank are 0 when the batch has no positive
                                             // (rank also when lambda_rank is 0)
};

// The counts the means divide by. Data-parallel ranks pass the whole global batch's counts, so that their
// terms add up to the loss of the batch trained in one process.
struct LossCounts {
  double positives = 0, negatives = 0;
  double ranked_images = 0;  // images with at least one positive: what L4's mean divides by
};

// The positive and negative anchors of `targets`, and its images with a positive.
LossCounts loss_counts(const AnchorTargets& targets);

// `counts`: what the means divide by (clamped to 1); null: the batch's own.
LossTerms grasp_loss(const torch::Tensor& raw, const AnchorTargets& targets, const LossWeights& weights,
                     const LossCounts* counts = nullptr);

}  // namespace ragrasp
