#include "models/mobilevit_block.h"

#include "models/mobilevit_transformer.h"

namespace ragrasp::models {

namespace F = torch::nn::functional;

MobileViTBlockImpl::MobileViTBlockImpl(const MobileViTBlockOptions& o) : options(o) {
  local_rep = torch::nn::Sequential();
  local_rep->push_back("conv_3x3", ConvLayer(ConvLayerOptions(o.channels(), o.channels(), 3)));
  local_rep->push_back("conv_1x1",
                       ConvLayer(ConvLayerOptions(o.channels(), o.dim(), 1).use_norm(false).use_act(false)));
  register_module("local_rep", local_rep);

  global_rep = torch::nn::Sequential();
  for (int64_t i = 0; i < o.layers(); ++i)
    global_rep->push_back(
        MobileViTTransformer(MobileViTTransformerOptions(o.dim(), o.ffn_dim()).heads(o.heads()).dropout(o.dropout())));
  global_rep->push_back(torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.dim()})));
  register_module("global_rep", global_rep);

  conv_proj = register_module("conv_proj", ConvLayer(ConvLayerOptions(o.dim(), o.channels(), 1)));
  fusion = register_module("fusion", ConvLayer(ConvLayerOptions(2 * o.channels(), o.channels(), 3)));
}

torch::Tensor MobileViTBlockImpl::forward(const torch::Tensor& x) {
  auto fm = local_rep->forward(x);
  // The batch is left as -1 in every reshape so that a traced graph (ragrasp export) takes any batch size.
  const int64_t dim = fm.size(1), height = fm.size(2), width = fm.size(3);
  const int64_t p = options.patch();
  // Sizes that are not a multiple of the patch are resized up to one and back, as ml-cvnets does.
  const int64_t new_h = (height + p - 1) / p * p, new_w = (width + p - 1) / p * p;
  const bool resized = new_h != height || new_w != width;
  if (resized)
    fm = F::interpolate(fm, F::InterpolateFuncOptions()
                                .size(std::vector<int64_t>{new_h, new_w})
                                .mode(torch::kBilinear)
                                .align_corners(false));
  const int64_t nh = new_h / p, nw = new_w / p;
  // [B, d, nh, p, nw, p] -> [B, p, p, nh, nw, d] -> [B*p*p, nh*nw, d]: tokens at the same position inside
  // each patch form one sequence.
  auto patches = fm.reshape({-1, dim, nh, p, nw, p}).permute({0, 3, 5, 2, 4, 1}).reshape({-1, nh * nw, dim});
  patches = global_rep->forward(patches);
  fm = patches.reshape({-1, p, p, nh, nw, dim}).permute({0, 5, 3, 1, 4, 2}).reshape({-1, dim, new_h, new_w});
  if (resized)
    fm = F::interpolate(fm, F::InterpolateFuncOptions()
                                .size(std::vector<int64_t>{height, width})
                                .mode(torch::kBilinear)
                                .align_corners(false));
  fm = conv_proj->forward(fm);
  return fusion->forward(torch::cat({x, fm}, 1));
}

}  // namespace ragrasp::models
