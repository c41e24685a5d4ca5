#include "ragrasp/ram/grasp_loss.h"

#include <algorithm>
#include <cstdint>

namespace ragrasp {

LossCounts loss_counts(const AnchorTargets& targets) {
  const auto positives = static_cast<double>(targets.positive.sum().item<std::int64_t>());
  const auto ranked = static_cast<double>(targets.positive.flatten(1).any(1).sum().item<std::int64_t>());
  return {positives, static_cast<double>(targets.positive.numel()) - positives, ranked};
}

LossTerms grasp_loss(const torch::Tensor& raw, const AnchorTargets& targets, const LossWeights& weights,
                     const LossCounts* counts) {
  TORCH_CHECK(targets.positive.dim() == 4, "grasp_loss: targets.positive must be [N, k, Hg, Wg]");
  const auto n = targets.positive.size(0), k = targets.positive.size(1);
  const auto hg = targets.positive.size(2), wg = targets.positive.size(3);
  TORCH_CHECK(raw.dim() == 4 && raw.size(0) == n && raw.size(1) == kFieldsPerAnchor * k && raw.size(2) == hg &&
                  raw.size(3) == wg,
              "grasp_loss: raw ", raw.sizes(), " does not match targets ", targets.positive.sizes());
  // At least float32: a half-precision sum over the ~10^6 negatives of a batch would overflow.
  const auto type = torch::promote_types(raw.scalar_type(), torch::kFloat);
  const auto fields = raw.to(type).unflatten(1, {k, kFieldsPerAnchor});  // [N, k, 6, Hg, Wg]
  const auto confidence = fields.select(2, 0);
  const auto offsets = fields.narrow(2, 1, 5);

  const auto pos = targets.positive.to(raw.device(), type);
  const auto neg = 1 - pos;
  // Means as sums over a mask divided by the count, clamped to 1 so that an empty set gives 0, not NaN;
  // the batch's own counts need no host synchronisation.
  const auto given = [&](double n) { return torch::full({}, std::max(n, 1.0), pos.options()); };
  const auto n_pos = counts ? given(counts->positives) : pos.sum().clamp_min(1);
  const auto n_neg = counts ? given(counts->negatives) : neg.sum().clamp_min(1);

  // The confidence target of a positive is its label's weight: 1 for plain labels, less for the outer
  // grasps of weighted labels (ragrasp/core/label_weighting.h); 0 elsewhere.
  const auto weight = targets.weight.to(raw.device(), type) * pos;
  const auto bce = torch::binary_cross_entropy_with_logits(confidence, weight, {}, {}, at::Reduction::None);
  LossTerms terms;
  terms.pos = (bce * pos).sum() / n_pos;
  terms.neg = (bce * neg).sum() / n_neg;

  if (targets.candidates.defined()) {
    // The nearest assignment: each positive learns the label its prediction is closest to, with that label's
    // weight. Empty slots get an error no label reaches; negatives then pick one, which pos zeroes.
    const auto candidates = targets.candidates.to(raw.device(), type);  // [N, k, M, 5, Hg, Wg]
    const auto squared =
        (offsets.unsqueeze(2) - candidates)
            .square()
            .sum(3)
            .masked_fill(targets.candidate_valid.to(raw.device()).logical_not(), 1e30);  // [N, k, M, Hg, Wg]
    const auto [nearest, slot] = squared.min(2, /*keepdim=*/true);
    const auto slot_weight = targets.candidate_weight.to(raw.device(), type).gather(2, slot);
    terms.reg = (nearest * slot_weight).squeeze(2).mul(pos).sum() / (5 * n_pos);
  } else {
    const auto target = targets.offsets.to(raw.device(), type);
    const auto squared = (offsets - target).square().sum(2);  // [N, k, Hg, Wg]
    terms.reg = (squared * weight).sum() / (5 * n_pos);
  }

  if (weights.rank > 0) {
    const auto scores = confidence.flatten(1);  // [N, k * Hg * Wg]
    const auto positive = pos.flatten(1) > 0;
    const auto ranked = positive.any(1).to(type);
    // A finite fill rather than -inf: an image without positives would otherwise give inf - inf and NaN
    // gradients, which the mask below could not zero.
    const auto positive_lse = scores.masked_fill(positive.logical_not(), -1e4).logsumexp(1);
    const auto n_ranked = counts ? given(counts->ranked_images) : ranked.sum().clamp_min(1);
    terms.rank = ((scores.logsumexp(1) - positive_lse) * ranked).sum() / n_ranked;
  } else {
    terms.rank = torch::zeros({}, pos.options());
  }

  terms.total = weights.pos * terms.pos + weights.neg * terms.neg + weights.reg * terms.reg + weights.rank * terms.rank;
  return terms;
}

}  // namespace ragrasp
