#pragma once
// A stand-in for Apple's ImageNet MobileViT-S checkpoint (`mobilevit_s.pt`, ml-cvnets' layout): the backbone
// keys at the top level (`conv_1.`, `layer_1.` ... `layer_5.`) plus the classifier's (`conv_1x1_exp.`,
// `classifier.fc.`), written as Python's torch.save writes a state dict (torch::pickle_save's zip archive).
#include <torch/serialize.h>

#include <fstream>
#include <string>

#include "models/grasp_net.h"

namespace ragrasp::testing {

// Writes `net`'s backbone (its current values) under Apple's names to `path`.
inline void write_imagenet_checkpoint(models::GraspNet& net, const std::string& path) {
  c10::Dict<std::string, torch::Tensor> dict;
  const std::string prefix = "backbone.";
  for (const auto& p : net->named_parameters())
    if (p.key().rfind(prefix, 0) == 0) dict.insert(p.key().substr(prefix.size()), p.value().detach().clone());
  for (const auto& b : net->named_buffers())
    if (b.key().rfind(prefix, 0) == 0) dict.insert(b.key().substr(prefix.size()), b.value().clone());
  dict.insert("conv_1x1_exp.block.conv.weight", torch::zeros({640, 160, 1, 1}));
  dict.insert("classifier.fc.weight", torch::zeros({1000, 640}));
  dict.insert("classifier.fc.bias", torch::zeros({1000}));
  const std::vector<char> bytes = torch::pickle_save(dict);
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace ragrasp::testing
