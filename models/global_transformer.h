#pragma once
// The global transformer of RAGT and RAST (docs/method.md §6): the feature map's H*W positions as tokens
// (row-major) plus a fixed sinusoidal position code, L pre-norm encoder layers as PyTorch's
// nn.TransformerEncoderLayer(norm_first=True) computes them (ReLU feed-forward), and a final LayerNorm.
// Names follow PyTorch, including the encoder's registered but unused template layer
// `transformer_encoder_layer`, which the authors' checkpoints and the paper's parameter counts contain.
#include <torch/torch.h>

#include "ragrasp/core/config.h"

namespace ragrasp::models {

// The fixed code pe[p][2i] = sin(p / 10000^(2i/d)), pe[p][2i+1] = cos(...), shape [1, tokens, d].
torch::Tensor sinusoidal_position_code(int64_t tokens, int64_t dim);

// Holds the code for the configured token count as the buffer `pe`; other counts are computed on the fly.
class PositionEncodingImpl : public torch::nn::Module {
 public:
  PositionEncodingImpl(int64_t tokens, int64_t dim);
  torch::Tensor forward(const torch::Tensor& tokens);  // [B, T, d] + code

 private:
  torch::Tensor pe;
};
TORCH_MODULE(PositionEncoding);

// PyTorch's nn.MultiheadAttention parameters: in_proj_weight [3d, d], in_proj_bias, out_proj.
class TokenAttentionImpl : public torch::nn::Module {
 public:
  TokenAttentionImpl(int64_t dim, int64_t heads, double dropout);
  torch::Tensor forward(const torch::Tensor& x);  // self-attention over [B, T, d]

 private:
  int64_t heads_;
  double dropout_;
  torch::Tensor in_proj_weight, in_proj_bias;
  torch::nn::Linear out_proj{nullptr};
};
TORCH_MODULE(TokenAttention);

struct EncoderLayerOptions {
  EncoderLayerOptions(int64_t dim, int64_t ffn_dim) : dim_(dim), ffn_dim_(ffn_dim) {}
  TORCH_ARG(int64_t, dim);
  TORCH_ARG(int64_t, ffn_dim);
  TORCH_ARG(int64_t, heads) = kAttentionHeads;
  TORCH_ARG(double, dropout) = kAuthorsDropout;
};

class EncoderLayerImpl : public torch::nn::Module {
 public:
  explicit EncoderLayerImpl(const EncoderLayerOptions& options);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  double dropout_;
  TokenAttention self_attn{nullptr};
  torch::nn::Linear linear1{nullptr}, linear2{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
};
TORCH_MODULE(EncoderLayer);

// nn.TransformerEncoder: `layers` and the final `norm`.
class EncoderStackImpl : public torch::nn::Module {
 public:
  EncoderStackImpl(const EncoderLayerOptions& layer, int64_t depth);
  torch::Tensor forward(torch::Tensor x);

 private:
  torch::nn::ModuleList layers{nullptr};
  torch::nn::LayerNorm norm{nullptr};
};
TORCH_MODULE(EncoderStack);

struct GlobalTransformerOptions {
  GlobalTransformerOptions(int64_t dim, int64_t ffn_dim, int64_t tokens)
      : dim_(dim), ffn_dim_(ffn_dim), tokens_(tokens) {}
  TORCH_ARG(int64_t, dim);
  TORCH_ARG(int64_t, ffn_dim);
  TORCH_ARG(int64_t, tokens);  // H*W at the configured input size: the size of the stored position code
  TORCH_ARG(int64_t, heads) = kAttentionHeads;
  TORCH_ARG(int64_t, layers) = 4;
  TORCH_ARG(double, dropout) = kAuthorsDropout;
};

class GlobalTransformerImpl : public torch::nn::Module {
 public:
  explicit GlobalTransformerImpl(const GlobalTransformerOptions& options);
  torch::Tensor forward(const torch::Tensor& x);  // [B, C, H, W] -> [B, C, H, W]

  GlobalTransformerOptions options;

 private:
  PositionEncoding position_encoding{nullptr};
  EncoderLayer transformer_encoder_layer{nullptr};  // the unused template, kept for layout and counts
  EncoderStack transformer_encoder{nullptr};
};
TORCH_MODULE(GlobalTransformer);

}  // namespace ragrasp::models
