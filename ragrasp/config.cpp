#include "ragrasp/config.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <functional>
#include <set>
#include <sstream>
#include <vector>

#include <fmt/format.h>

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

const std::map<std::string, Architecture> kArchitectures = {
    {"ragt2", Architecture::kRagt2}, {"ragt3", Architecture::kRagt3},
    {"rast", Architecture::kRast}, {"rara", Architecture::kRara}};

const std::map<std::string, LabelAssignment> kAssignments = {{"last", LabelAssignment::kLast},
                                                             {"central", LabelAssignment::kCentral},
                                                             {"nearest", LabelAssignment::kNearest}};

const std::map<std::string, models::Initialisation> kInitialisations = {
    {"pytorch", models::Initialisation::kPytorch}, {"zero_residual", models::Initialisation::kZeroResidual}};

// The config name of an enum value: its key in `names`.
template <typename E>
std::string name_of(const std::map<std::string, E>& names, E value) {
  for (const auto& [name, v] : names)
    if (v == value) return name;
  return "?";
}

// Deep-merges `over` onto `base` (maps merge key by key; anything else replaces).
YAML::Node merge(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const auto key = kv.first.as<std::string>();
    out[key] = out[key] ? merge(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}

YAML::Node load_with_bases(const fs::path& path, std::vector<fs::path>& chain) {
  if (!fs::exists(path)) {
    std::string by = chain.empty() ? "" : fmt::format(" (named as base: by {})", chain.back().string());
    throw ConfigError(fmt::format("{}: no such config file{}", path.string(), by));
  }
  for (const auto& seen : chain)
    if (fs::equivalent(seen, path)) throw ConfigError(fmt::format("{}: base files form a cycle", path.string()));
  YAML::Node node;
  try {
    node = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw ConfigError(fmt::format("{}: not valid YAML: {}", path.string(), e.what()));
  }
  if (node.IsNull()) node = YAML::Node(YAML::NodeType::Map);
  if (!node.IsMap()) throw ConfigError(fmt::format("{}: the top level must be a mapping", path.string()));
  chain.push_back(path);
  if (node["base"]) {
    const fs::path base = path.parent_path() / node["base"].as<std::string>();
    YAML::Node merged = merge(load_with_bases(base, chain), node);
    merged.remove("base");
    return merged;
  }
  return node;
}

// Reads the keys of one mapping, remembering which were read so that the rest can be reported.
class Section {
 public:
  Section(const YAML::Node& node, std::string file, std::string prefix)
      : node_(node), present_(node.IsDefined() && !node.IsNull()),  // `key:` with nothing under it = absent
        file_(std::move(file)), prefix_(std::move(prefix)) {
    if (present_ && !node_.IsMap()) fail(prefix_.empty() ? "top level" : prefix_, "must be a mapping");
  }

  template <typename T>
  void read(const std::string& key, T& value, const std::function<bool(const T&)>& valid = nullptr,
            const std::string& allowed = "") {
    known_.insert(key);
    if (!present_) return;
    const YAML::Node& self = node_;  // const lookup: a missing key must not be created
    const YAML::Node item = self[key];
    if (!item.IsDefined()) return;
    try {
      value = item.as<T>();
    } catch (const YAML::Exception&) {
      fail(path(key), fmt::format("has the wrong type: expected {}", type_name<T>()));
    }
    if (valid && !valid(value)) fail(path(key), "is not allowed: " + allowed);
  }

  Section child(const std::string& key) {
    known_.insert(key);
    if (!present_) return Section(YAML::Node(YAML::NodeType::Undefined), file_, path(key));
    const YAML::Node& self = node_;
    return Section(self[key], file_, path(key));
  }

  // Every key that was not read is unknown.
  void finish() const {
    if (!present_) return;
    for (const auto& kv : node_) {
      const auto key = kv.first.as<std::string>();
      if (!known_.count(key)) {
        std::ostringstream allowed;
        for (const auto& k : known_) allowed << (allowed.tellp() ? ", " : "") << k;
        fail(path(key), fmt::format("is not a known key (allowed here: {})", allowed.str()));
      }
    }
  }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw ConfigError(fmt::format("{}: key '{}' {}", file_, key, problem));
  }

  std::string path(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

 private:
  template <typename T>
  static std::string type_name() {
    if constexpr (std::is_same_v<T, std::string>) return "a string";
    else if constexpr (std::is_floating_point_v<T>) return "a number";
    else if constexpr (std::is_same_v<T, bool>) return "true or false";
    else return "an integer";
  }

  YAML::Node node_;
  bool present_;
  std::string file_, prefix_;
  std::set<std::string> known_;
};

template <typename T>
std::function<bool(const T&)> positive() {
  return [](const T& v) { return v > 0; };
}

template <typename T>
std::function<bool(const T&)> non_negative() {
  return [](const T& v) { return v >= 0; };
}

// Reads `key`, one of the names in `names`, into the enum `value`; `allowed` lists them for the error.
template <typename E>
void read_choice(Section& s, const std::string& key, const std::map<std::string, E>& names, E& value,
                 const std::string& allowed) {
  std::string name = name_of(names, value);
  s.read<std::string>(key, name, [&](const std::string& n) { return names.count(n) > 0; }, allowed);
  value = names.at(name);
}

void read_model(Section s, ModelConfig& m) {
  s.read<std::string>("name", m.name);
  read_choice(s, "architecture", kArchitectures, m.architecture, "one of ragt2, ragt3, rast, rara");
  s.read<int>("anchors", m.anchors, positive<int>(), "an integer k >= 1");
  s.read<double>("anchor_w", m.anchor_w, positive<double>(), "a positive width in input pixels");
  s.read<double>("anchor_h", m.anchor_h, positive<double>(), "a positive height in input pixels");
  s.read<int>("input_size", m.input_size, [](const int& v) { return v >= 64 && v % 32 == 0; },
              "a multiple of 32, at least 64");
  s.read<double>("dropout", m.dropout, [](const double& v) { return v >= 0 && v < 1; }, "in [0, 1)");
  s.read<std::string>("pretrained", m.pretrained);
  if (!m.pretrained.empty() && !fs::exists(m.pretrained))
    s.fail(s.path("pretrained"), fmt::format("names a file that does not exist: {}", m.pretrained));
  read_choice(s, "init", kInitialisations, m.init, "pytorch or zero_residual");

  m.head = head_defaults(m.architecture);
  Section head = s.child("head");
  for (auto& [key, value] : m.head) head.read<int>(key, value, positive<int>(), "a positive width");
  head.finish();
  if (m.head.count("width") && m.head.at("width") % 4 != 0)
    head.fail(head.path("width"), "must be a multiple of the 4 attention heads");
  s.finish();
}

void read_train(Section s, TrainConfig& t) {
  s.read<int>("batch_size", t.batch_size, positive<int>(), "a positive integer");
  s.read<int>("epochs", t.epochs, positive<int>(), "a positive integer");
  s.read<double>("lambda_pos", t.lambda_pos, non_negative<double>(), "a number >= 0");
  s.read<double>("lambda_neg", t.lambda_neg, non_negative<double>(), "a number >= 0");
  s.read<double>("lambda_reg", t.lambda_reg, non_negative<double>(), "a number >= 0");
  s.read<unsigned>("seed", t.seed);
  s.read<double>("ema_decay", t.ema_decay, [](const double& v) { return v >= 0 && v < 1; },
                 "in [0, 1) (0: no average)");
  std::string precision = precision_name(t.precision);
  s.read<std::string>("precision", precision,
                      [](const std::string& p) { return p == "fp32" || p == "bf16" || p == "fp16"; },
                      "fp32, bf16 or fp16");
  t.precision = parse_precision(precision);
  s.read<int>("fp32_epochs", t.fp32_epochs, non_negative<int>(), "a number of epochs >= 0");
  read_choice(s, "assignment", kAssignments, t.assignment, "last, central or nearest");
  Section o = s.child("optimizer");
  o.read<double>("lr", t.optimizer.lr, positive<double>(), "a positive learning rate");
  auto unit = [](const double& v) { return v >= 0 && v < 1; };
  o.read<double>("beta1", t.optimizer.beta1, unit, "in [0, 1)");
  o.read<double>("beta2", t.optimizer.beta2, unit, "in [0, 1)");
  o.read<double>("eps", t.optimizer.eps, positive<double>(), "a positive number");
  o.read<double>("weight_decay", t.optimizer.weight_decay, non_negative<double>(), "a number >= 0");
  o.read<double>("clip_grad_norm", t.optimizer.clip_grad_norm, non_negative<double>(),
                 "a number >= 0 (0: no clipping)");
  o.finish();
  Section schedule = s.child("schedule");
  std::string decay = lr_decay_name(t.schedule.decay);
  schedule.read<std::string>("decay", decay, [](const std::string& d) { return d == "constant" || d == "cosine"; },
                             "constant or cosine");
  t.schedule.decay = parse_lr_decay(decay);
  schedule.read<std::int64_t>("warmup_steps", t.schedule.warmup_steps, non_negative<std::int64_t>(),
                              "a number of steps >= 0");
  schedule.read<double>("final_ratio", t.schedule.final_ratio, [](const double& v) { return v >= 0 && v <= 1; },
                        "in [0, 1]");
  schedule.finish();
  Section w = s.child("label_weights");
  w.read<bool>("enabled", t.label_weights.enabled);
  w.read<double>("centre_zone", t.label_weights.centre_zone, [](const double& v) { return v >= 0 && v <= 1; },
                 "in [0, 1]");
  w.read<double>("outer_weight", t.label_weights.outer_weight, [](const double& v) { return v > 0 && v <= 1; },
                 "in (0, 1]");
  w.finish();
  s.finish();
}

}  // namespace

std::string architecture_name(Architecture a) { return name_of(kArchitectures, a); }
std::string assignment_name(LabelAssignment assignment) { return name_of(kAssignments, assignment); }
std::string initialisation_name(models::Initialisation init) { return name_of(kInitialisations, init); }

const std::map<std::string, int>& head_defaults(Architecture a) {
  // RAGT-3's widths are the authors' (SPEC section 6); the others are chosen in configs/WIDTHS.md.
  static const std::map<Architecture, std::map<std::string, int>> defaults = {
      {Architecture::kRagt3,
       {{"downsample1_hidden", 192}, {"downsample1_out", 128}, {"convset1_out", 120}, {"downsample2_hidden", 240},
        {"downsample2_out", 160}, {"width", 240}, {"ffn_dim", 480}}},
      {Architecture::kRagt2, {{"downsample2_hidden", 256}, {"downsample2_out", 160}, {"width", 304}, {"ffn_dim", 608}}},
      {Architecture::kRast, {{"ffn_dim", 432}}},
      {Architecture::kRara, {{"attention_hidden", 352}, {"sppf_pooled", 288}, {"sppf_fuse_kernel", 3}}},
  };
  return defaults.at(a);
}

int stride_of(Architecture a) {
  return a == Architecture::kRagt2 || a == Architecture::kRagt3 ? 32 : 16;
}

int grid_size(const ModelConfig& model) { return model.input_size / stride_of(model.architecture); }

Config load_config(const std::string& path) {
  std::vector<fs::path> chain;
  const YAML::Node root = load_with_bases(fs::path(path), chain);
  Config config;
  config.path = path;
  Section top(root, path, "");
  read_model(top.child("model"), config.model);
  read_train(top.child("train"), config.train);
  top.finish();
  if (config.model.name.empty()) top.fail("model.name", "is missing: every config names its model");
  return config;
}

}  // namespace ragrasp
