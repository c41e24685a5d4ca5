#include "ragrasp/ram/registry.h"

#include <fmt/format.h>

#include <stdexcept>

#include "models/initialisation.h"
#include "models/ragt_head.h"
#include "models/rara_head.h"
#include "models/rast_head.h"

namespace ragrasp {

namespace {

// The width `key` of model.head; a config read from a file has every key of its architecture.
int64_t head_width(const ModelConfig& m, const std::string& key) {
  const auto it = m.head.find(key);
  if (it == m.head.end())
    throw std::invalid_argument(
        fmt::format("model {}: no model.head.{} (a {} head needs it)", m.name, key, name_of(m.architecture)));
  return it->second;
}

std::shared_ptr<models::GraspHeadImpl> build_head(const ModelConfig& m) {
  const auto w = [&](const std::string& key) { return head_width(m, key); };
  // The heads' transformers run on the stride-32 grid, also RAST's (whose output is at stride 16).
  const int64_t tokens = static_cast<int64_t>(m.input_size.width / 32) * (m.input_size.height / 32);
  switch (m.architecture) {
    case Architecture::kRagt3:
    case Architecture::kRagt2: {
      auto o = models::RagtHeadOptions(m.anchors, tokens)
                   .s8_path(m.architecture == Architecture::kRagt3)
                   .downsample2_hidden(w("downsample2_hidden"))
                   .downsample2_out(w("downsample2_out"))
                   .width(w("width"))
                   .ffn_dim(w("ffn_dim"))
                   .dropout(m.dropout);
      if (m.architecture == Architecture::kRagt3)
        o.downsample1_hidden(w("downsample1_hidden"))
            .downsample1_out(w("downsample1_out"))
            .convset1_out(w("convset1_out"));
      return std::make_shared<models::RagtHeadImpl>(o);
    }
    case Architecture::kRast:
      return std::make_shared<models::RastHeadImpl>(
          models::RastHeadOptions(m.anchors, tokens).ffn_dim(w("ffn_dim")).dropout(m.dropout));
    case Architecture::kRara:
      return std::make_shared<models::RaraHeadImpl>(models::RaraHeadOptions(m.anchors)
                                                        .attention_hidden(w("attention_hidden"))
                                                        .sppf_pooled(w("sppf_pooled"))
                                                        .sppf_fuse_kernel(w("sppf_fuse_kernel")));
  }
  throw std::logic_error("unknown architecture");
}

}  // namespace

models::GraspNet build_model(const ModelConfig& m) {
  models::GraspNet net(models::MobileViTBackbone(models::MobileViTBackboneOptions().dropout(m.dropout)), build_head(m));
  models::initialise(*net, m.init);
  return net;
}

void copy_weights(models::GraspNet& from, models::GraspNet& to) {
  torch::NoGradGuard no_grad;
  auto source = from->named_parameters();
  for (const auto& b : from->named_buffers()) source.insert(b.key(), b.value());
  auto target = to->named_parameters();
  for (const auto& b : to->named_buffers()) target.insert(b.key(), b.value());
  // Names first, then shapes: a model of another layout is named by a tensor it lacks.
  for (const auto& t : target)
    if (source.find(t.key()) == nullptr)
      throw std::runtime_error(fmt::format("copy_weights: the source has no tensor '{}'", t.key()));
  for (const auto& s : source)
    if (target.find(s.key()) == nullptr)
      throw std::runtime_error(fmt::format("copy_weights: the target has no tensor '{}'", s.key()));
  for (const auto& t : target) {
    const torch::Tensor& s = *source.find(t.key());
    if (!s.sizes().equals(t.value().sizes()))
      throw std::runtime_error(fmt::format("copy_weights: '{}' is {} in the source, {} in the target", t.key(),
                                           c10::str(s.sizes()), c10::str(t.value().sizes())));
  }
  for (auto& t : target) t.value().copy_(*source.find(t.key()));
}

models::GraspNet clone_model(const ModelConfig& model, models::GraspNet& net) {
  models::GraspNet copy = build_model(model);
  copy->to(net->parameters().front().device());
  copy_weights(net, copy);
  copy->eval();
  return copy;
}

}  // namespace ragrasp
