#include "ragrasp/io/weights.h"

#include <fmt/format.h>

#include <map>
#include <set>
#include <sstream>

#include "ragrasp/core/text.h"
#include "ragrasp/io/checkpoint.h"

namespace ragrasp {

namespace {

bool is_backbone_key(const std::string& key) { return starts_with(key, "conv_1.") || starts_with(key, "layer_"); }

bool is_position_code(const std::string& name) { return ends_with(name, "position_encoding.pe"); }

std::map<std::string, torch::Tensor> model_tensors(models::GraspNet& net) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : net->named_parameters()) out[p.key()] = p.value();
  for (const auto& b : net->named_buffers()) out[b.key()] = b.value();
  return out;
}

std::string shape_str(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

// Lists at most 20 problems, then how many more.
std::string listing(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size() && i < 20; ++i) out += "\n  " + items[i];
  if (items.size() > 20) out += fmt::format("\n  ... and {} more", items.size() - 20);
  return out;
}

void copy_into(torch::Tensor& target, const torch::Tensor& source) {
  torch::NoGradGuard no_grad;
  target.copy_(source.to(target.dtype()));
}

// Copies the selected keys; `required` are the model names that must all be present.
LoadSummary load_selected(models::GraspNet& net, const PythonStateDict& dict, const std::string& path,
                          const std::function<bool(const std::string&)>& required, bool reject_unexpected,
                          std::string kind) {
  auto tensors = model_tensors(net);
  LoadSummary summary;
  summary.kind = std::move(kind);
  std::vector<std::string> unexpected, mismatched, missing;
  std::set<std::string> seen;
  for (const auto& [key, value] : dict.entries) {
    const std::string name = ragrasp_name_for(key);
    if (name.empty() || (!reject_unexpected && !required(name))) {
      summary.ignored.push_back(key);
      continue;
    }
    auto it = tensors.find(name);
    if (it == tensors.end()) {
      unexpected.push_back(key);
      continue;
    }
    seen.insert(name);
    if (it->second.sizes() != value.sizes()) {
      if (is_position_code(name)) {  // another input size: the model recomputes its code
        summary.ignored.push_back(key);
        continue;
      }
      mismatched.push_back(fmt::format("{}: file {} vs model {}", key, shape_str(value), shape_str(it->second)));
      continue;
    }
    copy_into(it->second, value);
    ++summary.loaded;
  }
  for (const auto& [name, tensor] : tensors)
    if (required(name) && !seen.count(name)) missing.push_back(name);
  if (!unexpected.empty() || !mismatched.empty() || !missing.empty()) {
    std::string message = fmt::format("{}: does not fit this model as {}", path, summary.kind);
    if (!mismatched.empty())
      message += fmt::format("\nshape mismatches ({}):{}", mismatched.size(), listing(mismatched));
    if (!missing.empty()) message += fmt::format("\nmissing keys ({}):{}", missing.size(), listing(missing));
    if (!unexpected.empty())
      message += fmt::format("\nunexpected keys ({}):{}", unexpected.size(), listing(unexpected));
    throw std::runtime_error(message);
  }
  return summary;
}

}  // namespace

std::string ragrasp_name_for(const std::string& key) {
  if (starts_with(key, "classifier.") || starts_with(key, "conv_1x1_exp.")) return "";
  return (is_backbone_key(key) ? "backbone." : "head.") + key;
}

LoadSummary load_authors_state_dict(models::GraspNet& net, const PythonStateDict& dict, const std::string& path) {
  return load_selected(
      net, dict, path, [](const std::string&) { return true; }, true, kAuthorsModel);
}

LoadSummary load_backbone_state_dict(models::GraspNet& net, const PythonStateDict& dict, const std::string& path) {
  return load_selected(
      net, dict, path, [](const std::string& name) { return starts_with(name, "backbone."); }, false,
      kImageNetBackbone);
}

LoadSummary load_weights(models::GraspNet& net, const std::string& path, const std::string& expected_model) {
  if (is_ragrasp_checkpoint(path)) {
    load_checkpoint(path, net, nullptr, expected_model);
    LoadSummary s;
    s.kind = kRagraspCheckpoint;
    s.loaded = static_cast<int>(model_tensors(net).size());
    return s;
  }
  const PythonStateDict dict = read_state_dict_or_wrapped(path, {"state_dict", "model"});
  bool has_head = false;
  for (const auto& entry : dict.entries) {
    const std::string name = ragrasp_name_for(entry.first);
    if (!name.empty() && !starts_with(name, "backbone.")) has_head = true;
  }
  return has_head ? load_authors_state_dict(net, dict, path) : load_backbone_state_dict(net, dict, path);
}

}  // namespace ragrasp
