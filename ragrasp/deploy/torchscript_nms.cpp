#include "ragrasp/deploy/torchscript_nms.h"

#include <stdexcept>
#include <string>
#include <vector>

#include "ragrasp/ram/anchor_coder.h"

namespace ragrasp {

namespace {

// The selection in TorchScript. Greedy NMS in the forward form: each kept grasp suppresses the later ones it
// covers, which keeps exactly the grasps that no more confident kept grasp covers (the library's rule). Only
// candidates close enough to overlap (centres nearer than the sum of the half diagonals) and within the angle
// get the exact polygon IoU: the intersection by clipping one rectangle against the other's edges.
constexpr const char* kSelectionSource = R"JIT(
def _signed_area(self, p: List[List[float]]) -> float:
    a = 0.0
    n = len(p)
    for i in range(n):
        j = (i + 1) % n
        a += p[i][0] * p[j][1] - p[j][0] * p[i][1]
    return 0.5 * a

def _intersection(self, p: List[List[float]], q: List[List[float]]) -> float:
    sign = 1.0
    if self._signed_area(q) < 0.0:
        sign = -1.0
    out = p
    n = len(q)
    for i in range(n):
        if len(out) == 0:
            break
        ax = q[i][0]
        ay = q[i][1]
        ex = q[(i + 1) % n][0] - ax
        ey = q[(i + 1) % n][1] - ay
        src = out
        out = src[0:0]
        m = len(src)
        for j in range(m):
            px = src[j][0]
            py = src[j][1]
            rx = src[(j + 1) % m][0]
            ry = src[(j + 1) % m][1]
            sp = sign * (ex * (py - ay) - ey * (px - ax))
            sr = sign * (ex * (ry - ay) - ey * (rx - ax))
            if sp >= 0.0:
                out.append([px, py])
                if sr < 0.0:
                    t = sp / (sp - sr)
                    out.append([px + t * (rx - px), py + t * (ry - py)])
            elif sr >= 0.0:
                t = sp / (sp - sr)
                out.append([px + t * (rx - px), py + t * (ry - py)])
    if len(out) < 3:
        return 0.0
    return abs(self._signed_area(out))

def _select_one(self, boxes: Tensor) -> Tensor:
    cand = boxes[boxes[:, 0] >= self.min_confidence]
    order = torch.sort(cand[:, 0], dim=0, descending=True, stable=True)[1]
    cand = cand.index_select(0, order).double()
    cx = cand[:, 1]
    cy = cand[:, 2]
    w = cand[:, 3]
    h = cand[:, 4]
    theta = torch.remainder(cand[:, 5], 180.0)
    t = theta * 0.017453292519943295
    c = torch.cos(t)
    s = torch.sin(t)
    wx = 0.5 * w * c
    wy = 0.5 * w * s
    hx = -0.5 * h * s
    hy = 0.5 * h * c
    xs = torch.stack([cx - wx - hx, cx + wx - hx, cx + wx + hx, cx - wx + hx], 1)
    ys = torch.stack([cy - wy - hy, cy + wy - hy, cy + wy + hy, cy - wy + hy], 1)
    polygons: List[List[List[float]]] = torch.stack([xs, ys], 2).tolist()
    areas: List[float] = (w * h).tolist()
    reach = 0.5 * torch.sqrt(w * w + h * h)
    alive = torch.ones_like(cx)
    kept: List[int] = []
    for i in range(cand.size(0)):
        if float(alive[i]) > 0.5:
            kept.append(i)
            if len(kept) >= self.max_grasps:
                break
            da = torch.abs(theta - theta[i])
            near = (alive > 0.5) & (torch.sqrt((cx - cx[i]) ** 2 + (cy - cy[i]) ** 2) < reach + reach[i]) & (torch.minimum(da, 180.0 - da) <= self.nms_angle)
            near[0:i + 1] = False
            others: List[int] = near.nonzero().flatten().tolist()
            for j in others:
                inter = self._intersection(polygons[i], polygons[j])
                union = areas[i] + areas[j] - inter
                if union > 0.0 and inter / union >= self.nms_iou:
                    alive[j] = 0.0
    index = torch.tensor(kept).to(cand.device)
    out = cand.index_select(0, index)
    out[:, 5] = theta.index_select(0, index)
    return out.to(boxes.dtype)

def select(self, boxes: Tensor) -> Tensor:
    out = torch.zeros([boxes.size(0), self.max_grasps, 6], dtype=boxes.dtype, device=boxes.device)
    for b in range(boxes.size(0)):
        kept = self._select_one(boxes[b])
        out[b, 0:kept.size(0)] = kept
    return out

def forward(self, images: Tensor) -> Tensor:
    return self.select(self.net.forward(images))
)JIT";

}  // namespace

torch::jit::Module with_grasp_selection(const torch::jit::Module& decoding_net, const NmsOptions& options) {
  if (options.max_grasps < 1)
    throw std::invalid_argument("an archive that selects grasps needs max_grasps >= 1, got " +
                                std::to_string(options.max_grasps));
  torch::jit::Module m("__torch__.ragrasp.GraspSelection");
  m.register_module("net", decoding_net);
  m.register_attribute("training", c10::BoolType::get(), false);
  m.register_attribute("min_confidence", c10::FloatType::get(), options.min_confidence);
  m.register_attribute("nms_iou", c10::FloatType::get(), options.iou);
  m.register_attribute("nms_angle", c10::FloatType::get(), options.angle_deg);
  m.register_attribute("max_grasps", c10::IntType::get(), static_cast<int64_t>(options.max_grasps));
  m.define(kSelectionSource);
  m.eval();
  return m;
}

torch::Tensor select_grasps(const torch::Tensor& decoded, const NmsOptions& options) {
  TORCH_CHECK(decoded.dim() == 3 && decoded.size(2) == 6, "select_grasps: expected [N, M, 6], got ", decoded.sizes());
  torch::Tensor out = torch::zeros({decoded.size(0), options.max_grasps, 6});
  auto o = out.accessor<float, 3>();
  for (int64_t b = 0; b < decoded.size(0); ++b) {
    std::vector<ScoredGrasp> candidates;
    for (const Detection& d : select_detections(decoded[b], 0, options.min_confidence))
      candidates.push_back({d.grasp, d.confidence});
    int row = 0;
    for (int k : rotated_nms(candidates, options)) {
      const ScoredGrasp& s = candidates[k];
      const double values[6] = {s.confidence, s.grasp.cx, s.grasp.cy,
                                s.grasp.w,    s.grasp.h,  s.grasp.theta * 180.0 / kPi};
      for (int f = 0; f < 6; ++f) o[b][row][f] = static_cast<float>(values[f]);
      ++row;
    }
  }
  return out;
}

}  // namespace ragrasp
