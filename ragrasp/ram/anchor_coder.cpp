#include "ragrasp/ram/anchor_coder.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace ragrasp {
namespace {

constexpr double kEps = 1e-6;  // docs/method.md §3
// Radians-to-degrees conversion puts a label meant to lie on a bin edge up to ~1e-13 degrees off it
// (pi/3 becomes 59.99999999999999); angles this close to an edge are taken to lie on it.
constexpr double kEdgeTolDeg = 1e-9;

struct Slot {
  int64_t index;    // the cell or bin
  double fraction;  // the position inside it, in [0, 1 - eps]
};

// Caps the fraction at 1 - eps, where the logit target reaches ln(1/eps), mirroring ln(eps) at 0: the
// authors' formula grows without bound as the fraction nears 1 (and is infinite at 1).
Slot capped(int64_t index, double fraction) { return {index, std::min(fraction, 1.0 - kEps)}; }

// Slot of v >= 0 among `count` slots of `width`. The index comes from the exact remainder, so that index
// and fraction always agree (floor(v / width) can round up when v lies just below an edge). A value past
// the last slot (x == the input's width, an angle of 180 degrees) is clamped into the last slot.
Slot locate(double v, double width, int64_t count) {
  const double r = std::fmod(v, width);
  const auto index = static_cast<int64_t>(std::llround((v - r) / width));
  if (index >= count) return capped(count - 1, (v - (count - 1) * width) / width);
  return capped(index, r / width);
}

// Bin of an angle in [0, 180] degrees: one on an edge starts the upper bin; 180 is clamped into the last.
Slot locate_angle(double degrees, double bin_deg, int64_t bins) {
  const double edge = std::round(degrees / bin_deg);
  if (std::fabs(degrees - edge * bin_deg) <= kEdgeTolDeg) {
    const auto index = static_cast<int64_t>(edge);
    if (index >= bins) return capped(bins - 1, 1.0);
    return {index, 0.0};
  }
  return locate(degrees, bin_deg, bins);
}

double logit_target(double fraction) { return std::log((fraction + kEps) / (1.0 - fraction)); }

}  // namespace

AnchorConfig anchor_config_of(const ModelConfig& model) {
  AnchorConfig a;
  a.anchors = model.anchors;
  a.anchor_w = model.anchor_w;
  a.anchor_h = model.anchor_h;
  a.stride = stride_of(model.architecture);
  a.input_size = model.input_size;
  return a;
}

AnchorTargets encode_targets(const std::vector<std::vector<Grasp>>& labels, const AnchorConfig& config,
                             const std::vector<std::vector<float>>* weights) {
  TORCH_CHECK(config.anchors > 0 && config.stride > 0 && config.grid_width() > 0 && config.grid_height() > 0,
              "encode_targets: bad AnchorConfig");
  TORCH_CHECK(weights == nullptr || weights->size() == labels.size(), "encode_targets: weights for ",
              weights ? weights->size() : 0, " images, labels for ", labels.size());
  const auto n = static_cast<int64_t>(labels.size());
  const int64_t k = config.anchors, gw = config.grid_width(), gh = config.grid_height();
  const double s = config.stride, width = config.input_size.width, height = config.input_size.height;
  const double bin = config.bin_deg();

  // Each kept label's anchor and targets, in file order.
  struct Encoded {
    int64_t b, a, i, j;
    std::array<float, 5> offsets;
    float weight;
  };
  std::vector<Encoded> encoded;
  for (int64_t b = 0; b < n; ++b) {
    const auto& image = labels[b];
    TORCH_CHECK(weights == nullptr || (*weights)[b].size() == image.size(), "encode_targets: image ", b, " has ",
                image.size(), " labels but ", (*weights)[b].size(), " weights");
    for (size_t l = 0; l < image.size(); ++l) {
      const Grasp& label = image[l];
      // Closed at the far edges: a flip maps a centre on the first pixel edge (0) onto them.
      if (!(label.cx >= 0 && label.cx <= width && label.cy >= 0 && label.cy <= height)) continue;
      TORCH_CHECK(std::isfinite(label.w) && std::isfinite(label.h) && label.w >= 0 && label.h >= 0 &&
                      std::isfinite(label.theta),
                  "encode_targets: image ", b, " label ", l, " has w ", label.w, ", h ", label.h, ", theta ",
                  label.theta);
      const Slot col = locate(label.cx, s, gw), row = locate(label.cy, s, gh);
      const Slot anchor = locate_angle(wrap_pi(label.theta) * 180.0 / kPi, bin, k);
      encoded.push_back(
          {b,
           anchor.index,
           row.index,
           col.index,
           {static_cast<float>(logit_target(col.fraction)), static_cast<float>(logit_target(row.fraction)),
            static_cast<float>(std::log(label.w / config.anchor_w + kEps)),
            static_cast<float>(std::log(label.h / config.anchor_h + kEps)),
            static_cast<float>(logit_target(anchor.fraction))},
           weights ? (*weights)[b][l] : 1.0f});
    }
  }

  AnchorTargets t;
  t.positive = torch::zeros({n, k, gh, gw}, torch::kBool);
  t.offsets = torch::zeros({n, k, 5, gh, gw}, torch::kFloat);
  t.weight = torch::zeros({n, k, gh, gw}, torch::kFloat);
  auto positive = t.positive.accessor<bool, 4>();
  auto offsets = t.offsets.accessor<float, 5>();
  auto weight = t.weight.accessor<float, 4>();
  const bool central = config.assignment != LabelAssignment::kLast;
  for (const Encoded& e : encoded) {
    const auto& o = e.offsets;
    if (positive[e.b][e.a][e.i][e.j] && central) {
      const auto squares = [](float x, float y, float t) { return x * x + y * y + t * t; };
      if (squares(o[0], o[1], o[4]) >=
          squares(offsets[e.b][e.a][0][e.i][e.j], offsets[e.b][e.a][1][e.i][e.j], offsets[e.b][e.a][4][e.i][e.j]))
        continue;
    }
    positive[e.b][e.a][e.i][e.j] = true;
    for (int f = 0; f < 5; ++f) offsets[e.b][e.a][f][e.i][e.j] = o[f];
    weight[e.b][e.a][e.i][e.j] = e.weight;
  }
  if (config.assignment != LabelAssignment::kNearest) return t;

  // Each label's slot on its anchor: the number of its anchor's labels before it in file order.
  const auto count = torch::zeros({n, k, gh, gw}, torch::kLong);
  auto held = count.accessor<int64_t, 4>();
  std::vector<int64_t> slots;
  slots.reserve(encoded.size());
  for (const Encoded& e : encoded) slots.push_back(held[e.b][e.a][e.i][e.j]++);
  const int64_t m = count.numel() == 0 ? 1 : std::max<int64_t>(1, count.max().item<int64_t>());  // one slot at least
  t.candidates = torch::zeros({n, k, m, 5, gh, gw}, torch::kFloat);
  t.candidate_weight = torch::zeros({n, k, m, gh, gw}, torch::kFloat);
  t.candidate_valid = torch::zeros({n, k, m, gh, gw}, torch::kBool);
  auto candidates = t.candidates.accessor<float, 6>();
  auto candidate_weight = t.candidate_weight.accessor<float, 5>();
  auto valid = t.candidate_valid.accessor<bool, 5>();
  for (size_t l = 0; l < encoded.size(); ++l) {
    const Encoded& e = encoded[l];
    const int64_t slot = slots[l];
    for (int f = 0; f < 5; ++f) candidates[e.b][e.a][slot][f][e.i][e.j] = e.offsets[f];
    candidate_weight[e.b][e.a][slot][e.i][e.j] = e.weight;
    valid[e.b][e.a][slot][e.i][e.j] = true;
    weight[e.b][e.a][e.i][e.j] = std::max(weight[e.b][e.a][e.i][e.j], e.weight);
  }
  return t;
}

torch::Tensor decode(const torch::Tensor& raw, const AnchorConfig& config) {
  const int64_t k = config.anchors;
  TORCH_CHECK(raw.dim() == 4 && raw.size(1) == kFieldsPerAnchor * k, "decode: expected [N, ", kFieldsPerAnchor * k,
              ", Hg, Wg], got ", raw.sizes());
  const double s = config.stride;
  const auto fields = raw.unflatten(1, {k, kFieldsPerAnchor}).permute({0, 3, 4, 1, 2});  // [N, Hg, Wg, k, 6]
  // Row, column and anchor indices as running sums of ones shaped like the input, so that a traced graph
  // follows the batch and grid sizes of later inputs instead of freezing the ones seen while tracing.
  // (Of the sum over the batch rather than its first image, so that an empty batch decodes to no rows.)
  const auto ones = torch::ones_like(fields.select(4, 0).sum(0));  // [Hg, Wg, k]
  const auto row = ones.cumsum(0) - 1, col = ones.cumsum(1) - 1, anchor = ones.cumsum(2) - 1;
  const auto f = [&](int64_t i) { return fields.select(4, i); };
  const auto confidence = torch::sigmoid(f(0));
  const auto cx = (col + torch::sigmoid(f(1))) * s;
  const auto cy = (row + torch::sigmoid(f(2))) * s;
  const auto w = torch::exp(f(3)) * config.anchor_w;
  const auto h = torch::exp(f(4)) * config.anchor_h;
  const auto theta = (anchor + torch::sigmoid(f(5))) * config.bin_deg();
  return torch::stack({confidence, cx, cy, w, h, theta}, 4).flatten(1, 3);
}

std::vector<Detection> select_detections(const torch::Tensor& decoded, int top_k, double threshold) {
  TORCH_CHECK(decoded.dim() == 2 && decoded.size(1) == 6, "select_detections: expected [M, 6], got ", decoded.sizes());
  TORCH_CHECK(top_k >= 0, "select_detections: top_k must be >= 0, got ", top_k);
  const auto rows = decoded.detach();
  // A stable sort breaks ties by row order, as argmax does.
  auto [confidence, order] = rows.select(1, 0).sort(/*stable=*/true, 0, /*descending=*/true);
  if (top_k > 0) {
    order = order.narrow(0, 0, std::min<int64_t>(top_k, order.size(0)));
  } else {
    order = order.masked_select(confidence >= threshold);
  }
  const auto picked = rows.index_select(0, order).to(torch::kCPU, torch::kDouble).contiguous();
  const auto p = picked.accessor<double, 2>();
  const torch::Tensor rows_of = order.to(torch::kCPU, torch::kLong).contiguous();
  const auto row = rows_of.accessor<int64_t, 1>();
  std::vector<Detection> out;
  out.reserve(picked.size(0));
  for (int64_t r = 0; r < picked.size(0); ++r) {
    out.push_back({p[r][0], Grasp{p[r][1], p[r][2], p[r][3], p[r][4], wrap_pi(p[r][5] * kPi / 180.0)}, row[r]});
  }
  return out;
}

}  // namespace ragrasp
