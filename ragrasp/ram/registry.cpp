#include "ragrasp/ram/registry.h"

#include <fmt/format.h>

#include <stdexcept>

#include "models/initialisation.h"
#include "models/ragt_head.h"
#include "models/rara_head.h"
#include "models/rast_head.h"

namespace ragrasp {

namespace {

std::shared_ptr<models::GraspHeadImpl> build_head(const ModelConfig& m) {
  const auto& w = m.head;
  const int64_t tokens32 = static_cast<int64_t>(m.input_size.width / 32) * (m.input_size.height / 32);
  switch (m.architecture) {
    case Architecture::kRagt3:
    case Architecture::kRagt2: {
      auto o = models::RagtHeadOptions(m.anchors, tokens32)
                   .s8_path(m.architecture == Architecture::kRagt3)
                   .downsample2_hidden(w.at("downsample2_hidden"))
                   .downsample2_out(w.at("downsample2_out"))
                   .width(w.at("width"))
                   .ffn_dim(w.at("ffn_dim"))
                   .dropout(m.dropout);
      if (m.architecture == Architecture::kRagt3)
        o.downsample1_hidden(w.at("downsample1_hidden"))
            .downsample1_out(w.at("downsample1_out"))
            .convset1_out(w.at("convset1_out"));
      return std::make_shared<models::RagtHeadImpl>(o);
    }
    case Architecture::kRast:
      return std::make_shared<models::RastHeadImpl>(
          models::RastHeadOptions(m.anchors, tokens32).ffn_dim(w.at("ffn_dim")).dropout(m.dropout));
    case Architecture::kRara:
      return std::make_shared<models::RaraHeadImpl>(models::RaraHeadOptions(m.anchors)
                                                        .attention_hidden(w.at("attention_hidden"))
                                                        .sppf_pooled(w.at("sppf_pooled"))
                                                        .sppf_fuse_kernel(w.at("sppf_fuse_kernel")));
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
  if (source.size() != target.size())
    throw std::runtime_error(fmt::format("copy_weights: {} tensors into a model of {}", source.size(), target.size()));
  for (auto& t : target) {
    const torch::Tensor* s = source.find(t.key());
    if (s == nullptr || !s->sizes().equals(t.value().sizes()))
      throw std::runtime_error(
          fmt::format("copy_weights: no tensor '{}' of shape {} in the source", t.key(), c10::str(t.value().sizes())));
    t.value().copy_(*s);
  }
}

models::GraspNet clone_model(const ModelConfig& model, models::GraspNet& net) {
  models::GraspNet copy = build_model(model);
  copy->to(net->parameters().front().device());
  copy_weights(net, copy);
  copy->eval();
  return copy;
}

}  // namespace ragrasp
