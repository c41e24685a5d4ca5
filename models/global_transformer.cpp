#include "models/global_transformer.h"

#include <cmath>

#include "models/attention.h"

namespace ragrasp::models {

namespace F = torch::nn::functional;

torch::Tensor sinusoidal_position_code(int64_t tokens, int64_t dim) {
  auto position = torch::arange(tokens, torch::kFloat).unsqueeze(1);
  auto div = torch::exp(torch::arange(0, dim, 2, torch::kFloat) * (-std::log(10000.0) / dim));
  auto pe = torch::zeros({tokens, dim});
  pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, torch::indexing::None, 2)},
                torch::sin(position * div));
  pe.index_put_({torch::indexing::Slice(), torch::indexing::Slice(1, torch::indexing::None, 2)},
                torch::cos(position * div).narrow(1, 0, dim / 2));
  return pe.unsqueeze(0);
}

PositionEncodingImpl::PositionEncodingImpl(int64_t tokens, int64_t dim) {
  pe = register_buffer("pe", sinusoidal_position_code(tokens, dim));
}

torch::Tensor PositionEncodingImpl::forward(const torch::Tensor& tokens) {
  if (tokens.size(1) == pe.size(1)) return tokens + pe;
  return tokens + sinusoidal_position_code(tokens.size(1), tokens.size(2)).to(tokens.options());
}

TokenAttentionImpl::TokenAttentionImpl(int64_t dim, int64_t heads, double dropout) : heads_(heads), dropout_(dropout) {
  TORCH_CHECK(dim % heads == 0, "attention width ", dim, " is not a multiple of ", heads, " heads");
  // PyTorch's initialisation: xavier-uniform projections, zero biases.
  in_proj_weight = register_parameter("in_proj_weight", torch::empty({3 * dim, dim}));
  torch::nn::init::xavier_uniform_(in_proj_weight);
  in_proj_bias = register_parameter("in_proj_bias", torch::zeros({3 * dim}));
  out_proj = register_module("out_proj", torch::nn::Linear(dim, dim));
  torch::nn::init::zeros_(out_proj->bias);
}

torch::Tensor TokenAttentionImpl::forward(const torch::Tensor& x) {
  const auto qkv = torch::linear(x, in_proj_weight, in_proj_bias);
  return out_proj->forward(fused_attention(qkv, heads_, dropout_, is_training()));
}

EncoderLayerImpl::EncoderLayerImpl(const EncoderLayerOptions& o) : dropout_(o.dropout()) {
  self_attn = register_module("self_attn", TokenAttention(o.dim(), o.heads(), o.dropout()));
  linear1 = register_module("linear1", torch::nn::Linear(o.dim(), o.ffn_dim()));
  linear2 = register_module("linear2", torch::nn::Linear(o.ffn_dim(), o.dim()));
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.dim()}).eps(1e-5)));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({o.dim()}).eps(1e-5)));
}

torch::Tensor EncoderLayerImpl::forward(const torch::Tensor& x) {
  auto drop = [this](const torch::Tensor& t) {
    return F::dropout(t, F::DropoutFuncOptions().p(dropout_).training(is_training()));
  };
  auto y = x + drop(self_attn->forward(norm1->forward(x)));
  return y + drop(linear2->forward(drop(torch::relu(linear1->forward(norm2->forward(y))))));
}

EncoderStackImpl::EncoderStackImpl(const EncoderLayerOptions& layer, int64_t depth) {
  layers = register_module("layers", torch::nn::ModuleList());
  for (int64_t i = 0; i < depth; ++i) layers->push_back(EncoderLayer(layer));
  norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({layer.dim()}).eps(1e-5)));
}

torch::Tensor EncoderStackImpl::forward(torch::Tensor x) {
  for (const auto& layer : *layers) x = layer->as<EncoderLayerImpl>()->forward(x);
  return norm->forward(x);
}

GlobalTransformerImpl::GlobalTransformerImpl(const GlobalTransformerOptions& o) : options(o) {
  const auto layer = EncoderLayerOptions(o.dim(), o.ffn_dim()).heads(o.heads()).dropout(o.dropout());
  position_encoding = register_module("position_encoding", PositionEncoding(o.tokens(), o.dim()));
  transformer_encoder_layer = register_module("transformer_encoder_layer", EncoderLayer(layer));
  transformer_encoder = register_module("transformer_encoder", EncoderStack(layer, o.layers()));
}

torch::Tensor GlobalTransformerImpl::forward(const torch::Tensor& x) {
  const int64_t channels = x.size(1), height = x.size(2), width = x.size(3);  // batch -1: traceable
  auto tokens = position_encoding->forward(x.flatten(2).transpose(1, 2));
  tokens = transformer_encoder->forward(tokens);
  return tokens.transpose(1, 2).reshape({-1, channels, height, width});
}

}  // namespace ragrasp::models
