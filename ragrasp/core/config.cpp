#include "ragrasp/core/config.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <functional>
#include <type_traits>
#include <vector>

#include "ragrasp/core/yaml_section.h"

// An input size in YAML: one number for a square, or [width, height].
template <>
struct YAML::convert<ragrasp::ImageSize> {
  static bool decode(const Node& node, ragrasp::ImageSize& size) {
    if (node.IsScalar()) {
      const int side = node.as<int>();
      size = {side, side};
      return true;
    }
    if (!node.IsSequence() || node.size() != 2) return false;
    size = {node[0].as<int>(), node[1].as<int>()};
    return true;
  }
};

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

// An input size in the reader's form: a square as one number.
YAML::Emitter& operator<<(YAML::Emitter& out, ImageSize size) {
  if (size.square()) return out << size.width;
  return out << YAML::Flow << YAML::BeginSeq << size.width << size.height << YAML::EndSeq;
}

Check<double> in_unit_interval() {
  return [](const double& v) { return v >= 0 && v < 1; };
}

// The schema: every key of a config in file order, with its type (the field's), its default (the struct's)
// and what is allowed. The reader (YAML -> Config) and the writer (Config -> YAML) both walk it, so that they
// cannot drift apart. A visitor V has:
//   value(key, field, check, allowed)   a scalar; `check` and `allowed` are for the reader
//   choice(key, field)                  an enum, by its names (ragrasp/core/choices.h)
//   choices(key, field)                 a list of distinct values of an enum, by their names
//   section(key, visit)                 a nested mapping, walked by visit(V&)
//   kReads                              whether the walk fills the config (the reader) or reads it
template <typename V>
void visit_model(V& v, ModelConfig& m) {
  v.value("name", m.name, Check<std::string>(), "");
  v.choice("architecture", m.architecture);
  v.value("anchors", m.anchors, positive<int>(), "an integer k >= 1");
  v.value("anchor_w", m.anchor_w, positive<double>(), "a positive width in input pixels");
  v.value("anchor_h", m.anchor_h, positive<double>(), "a positive height in input pixels");
  v.value("input_size", m.input_size, Check<ImageSize>([](const ImageSize& s) { return valid_input_size(s); }),
          kInputSizeRule);
  v.value("dropout", m.dropout, in_unit_interval(), "in [0, 1)");
  v.value("pretrained", m.pretrained, Check<std::string>(), "");
  v.choice("init", m.init);
  v.value("flip_average", m.flip_average, Check<bool>(), "");
  // The architecture decides which head keys there are; the reader has read it by now.
  if constexpr (V::kReads) m.head = head_defaults(m.architecture);
  v.section("head", [&](V& head) {
    for (auto& [key, width] : m.head) head.value(key, width, positive<int>(), "a positive width");
  });
}

template <typename V>
void visit_train(V& v, TrainConfig& t) {
  v.value("batch_size", t.batch_size, Check<int>([](const int& b) { return b >= 1 && b <= kMaxBatchSize; }),
          fmt::format("from 1 to {} images", kMaxBatchSize));
  v.value("epochs", t.epochs, positive<int>(), "a positive integer");
  v.value("lambda_pos", t.loss.pos, non_negative<double>(), "a number >= 0");
  v.value("lambda_neg", t.loss.neg, non_negative<double>(), "a number >= 0");
  v.value("lambda_reg", t.loss.reg, non_negative<double>(), "a number >= 0");
  v.value("lambda_rank", t.loss.rank, non_negative<double>(), "a number >= 0");
  v.value("seed", t.seed, Check<unsigned>(), "");
  v.value("ema_decay", t.ema_decay, in_unit_interval(), "in [0, 1) (0: no average)");
  v.choice("precision", t.precision);
  v.value("fp32_epochs", t.fp32_epochs, non_negative<int>(), "a number of epochs >= 0");
  v.section("progressive", [&](V& p) {
    p.value("input_size", t.progressive.input_size,
            Check<ImageSize>([](const ImageSize& s) { return valid_input_size(s); }), kInputSizeRule);
    p.value("epochs", t.progressive.epochs, non_negative<int>(), "a number of epochs >= 0 (0: off)");
  });
  v.choice("assignment", t.assignment);
  v.choice("epoch_views", t.epoch_views);
  v.choices("transforms", t.transforms);
  v.value("sync_batchnorm", t.sync_batchnorm, Check<bool>(), "");
  v.section("optimizer", [&](V& o) {
    o.value("lr", t.optimizer.lr, positive<double>(), "a positive learning rate");
    o.value("beta1", t.optimizer.beta1, in_unit_interval(), "in [0, 1)");
    o.value("beta2", t.optimizer.beta2, in_unit_interval(), "in [0, 1)");
    o.value("eps", t.optimizer.eps, positive<double>(), "a positive number");
    o.value("weight_decay", t.optimizer.weight_decay, non_negative<double>(), "a number >= 0");
    o.value("clip_grad_norm", t.optimizer.clip_grad_norm, non_negative<double>(), "a number >= 0 (0: no clipping)");
  });
  v.section("schedule", [&](V& s) {
    s.choice("decay", t.schedule.decay);
    s.value("warmup_steps", t.schedule.warmup_steps, non_negative<std::int64_t>(), "a number of steps >= 0");
    s.value("final_ratio", t.schedule.final_ratio, Check<double>([](const double& r) { return r >= 0 && r <= 1; }),
            "in [0, 1]");
  });
  v.section("label_weights", [&](V& w) {
    w.value("enabled", t.label_weights.enabled, Check<bool>(), "");
    w.value("centre_zone", t.label_weights.centre_zone, Check<double>([](const double& z) { return z >= 0 && z <= 1; }),
            "in [0, 1]");
    w.value("outer_weight", t.label_weights.outer_weight,
            Check<double>([](const double& o) { return o > 0 && o <= 1; }), "in (0, 1]");
  });
}

template <typename V>
void visit_config(V& v, Config& c) {
  v.section("model", [&](V& m) { visit_model(m, c.model); });
  v.section("train", [&](V& t) { visit_train(t, c.train); });
}

// Writes every key, in the schema's order. Numbers are written in the shortest form that reads back as the
// same value.
class Writer {
 public:
  static constexpr bool kReads = false;

  explicit Writer(YAML::Emitter& out) : out_(out) {}

  template <typename T>
  void value(const std::string& key, const T& value, const Check<T>&, const std::string&) {
    out_ << YAML::Key << key << YAML::Value;
    if constexpr (std::is_floating_point_v<T>)
      out_ << fmt::format("{}", value);
    else
      out_ << value;
  }

  template <typename E>
  void choice(const std::string& key, const E& value) {
    out_ << YAML::Key << key << YAML::Value << name_of(value);
  }
  template <typename E>
  void choices(const std::string& key, const std::vector<E>& values) {
    out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const E& value : values) out_ << name_of(value);
    out_ << YAML::EndSeq;
  }

  void section(const std::string& key, const std::function<void(Writer&)>& visit) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    visit(*this);
    out_ << YAML::EndMap;
  }

 private:
  YAML::Emitter& out_;
};

// Lists the dotted name of every key, in the schema's order.
class KeyLister {
 public:
  static constexpr bool kReads = false;

  KeyLister(std::vector<std::string>& keys, std::string prefix) : keys_(keys), prefix_(std::move(prefix)) {}

  template <typename T>
  void value(const std::string& key, const T&, const Check<T>&, const std::string&) {
    keys_.push_back(prefix_ + key);
  }
  template <typename E>
  void choice(const std::string& key, const E&) {
    keys_.push_back(prefix_ + key);
  }
  template <typename E>
  void choices(const std::string& key, const std::vector<E>&) {
    keys_.push_back(prefix_ + key);
  }
  void section(const std::string& key, const std::function<void(KeyLister&)>& visit) {
    KeyLister child(keys_, prefix_ + key + ".");
    visit(child);
  }

 private:
  std::vector<std::string>& keys_;
  std::string prefix_;
};

// Deep-merges `over` onto `base` (maps merge key by key; a key with nothing under it is absent and keeps the
// base's value; anything else replaces).
YAML::Node merge(const YAML::Node& base, const YAML::Node& over) {
  if (over.IsNull()) return YAML::Clone(base);
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const auto key = kv.first.as<std::string>();
    out[key] = out[key] ? merge(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}

YAML::Node load_with_bases(const fs::path& path, std::vector<fs::path>& chain) {
  const std::string by = chain.empty() ? "" : fmt::format(" (named as base: by {})", chain.back().string());
  if (fs::is_directory(path)) throw ConfigError(fmt::format("{}: a folder, not a config file{}", path.string(), by));
  if (!fs::exists(path)) throw ConfigError(fmt::format("{}: no such config file{}", path.string(), by));
  for (const auto& seen : chain)
    if (fs::equivalent(seen, path)) throw ConfigError(fmt::format("{}: base files form a cycle", path.string()));
  YAML::Node node = parse_mapping([&] { return YAML::LoadFile(path.string()); }, path.string());
  if (!node["base"]) return node;
  // One file, or a list merged in its order: a model's paper config, then a recipe that holds for any model.
  const YAML::Node named = node["base"];
  std::vector<YAML::Node> bases;
  if (named.IsSequence())
    for (const YAML::Node& each : named) bases.push_back(each);
  else
    bases.push_back(named);
  const auto names_a_file = [](const YAML::Node& n) { return n.IsScalar() && !n.as<std::string>().empty(); };
  if (bases.empty() || !std::all_of(bases.begin(), bases.end(), names_a_file))
    throw ConfigError(
        fmt::format("{}: key 'base' must name a config file or a list of them (relative to this one)", path.string()));
  chain.push_back(path);  // the files above this one, for the cycle check: a base two siblings share is none
  YAML::Node merged;
  for (const YAML::Node& base : bases)
    merged = merge(merged, load_with_bases(path.parent_path() / base.as<std::string>(), chain));
  chain.pop_back();
  merged = merge(merged, node);
  merged.remove("base");
  return merged;
}

Config config_of(const YAML::Node& root, const std::string& origin) {
  Config config;
  config.path = origin;
  Section top(root, origin, "");
  visit_config(top, config);
  top.finish();
  const ModelConfig& m = config.model;
  if (m.name.empty()) top.fail("model.name", "is missing: every config names its model");
  if (config.train.precision == Precision::kInt8)
    top.fail("train.precision",
             "is int8, an inference precision (detect, evaluate, bench, serve, export --precision int8): "
             "training runs in fp32, bf16 or fp16");
  const ProgressiveResize& p = config.train.progressive;
  const ImageSize small = p.input_size, full = m.input_size;
  if (p.epochs > 0 && (small.width >= full.width || small.height >= full.height))
    top.fail("train.progressive.input_size",
             fmt::format("is {} px: the first epochs' size must be below model.input_size ({} px)",
                         input_size_name(small), input_size_name(full)));
  if (p.epochs > 0 &&
      static_cast<long long>(small.width) * full.height != static_cast<long long>(small.height) * full.width)
    top.fail("train.progressive.input_size",
             fmt::format("is {} px: the first epochs' size must have the shape of model.input_size ({} px)",
                         input_size_name(small), input_size_name(full)));
  if (m.head.count("width") && m.head.at("width") % kAttentionHeads != 0)
    top.fail("model.head.width", fmt::format("must be a multiple of the {} attention heads", kAttentionHeads));
  // A 'same' convolution keeps the map's size only with an odd kernel; RARA's SPPF adds its input back.
  if (m.head.count("sppf_fuse_kernel") && m.head.at("sppf_fuse_kernel") % 2 == 0)
    top.fail("model.head.sppf_fuse_kernel", "must be odd, so that the fused map keeps its size");
  return config;
}

}  // namespace

Config load_config(const std::string& path) {
  std::vector<fs::path> chain;
  return config_of(load_with_bases(fs::path(path), chain), path);
}

Config config_from_yaml(const std::string& yaml, const std::string& origin) {
  const YAML::Node root = parse_mapping([&] { return YAML::Load(yaml); }, origin);
  if (root["base"]) throw ConfigError(fmt::format("{}: key 'base' is only allowed in a config file", origin));
  return config_of(root, origin);
}

std::string config_to_yaml(const Config& config, const std::string& comment) {
  YAML::Emitter out;
  if (!comment.empty()) out << YAML::Comment(comment);
  out << YAML::BeginMap;
  Writer writer(out);
  Config fields = config;  // the walk takes the fields by reference; the writer only reads them
  visit_config(writer, fields);
  out << YAML::EndMap;
  if (!out.good()) throw std::logic_error("config_to_yaml: " + out.GetLastError());
  return std::string(out.c_str()) + "\n";
}

std::vector<std::string> config_keys() {
  std::vector<std::string> keys;
  for (const Choice<Architecture>& a : choice_names(Architecture{})) {
    Config config;
    config.model.architecture = a.value;
    config.model.head = head_defaults(a.value);
    std::vector<std::string> these;
    KeyLister lister(these, "");
    visit_config(lister, config);
    for (const std::string& key : these)
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
  }
  return keys;
}

const std::map<std::string, int>& head_defaults(Architecture a) {
  static const std::map<Architecture, std::map<std::string, int>> defaults = {
      {Architecture::kRagt3,
       {{"downsample1_hidden", kRagt3Widths.downsample1_hidden},
        {"downsample1_out", kRagt3Widths.downsample1_out},
        {"convset1_out", kRagt3Widths.convset1_out},
        {"downsample2_hidden", kRagt3Widths.downsample2_hidden},
        {"downsample2_out", kRagt3Widths.downsample2_out},
        {"width", kRagt3Widths.width},
        {"ffn_dim", kRagt3Widths.ffn_dim}}},
      {Architecture::kRagt2,
       {{"downsample2_hidden", kRagt2Widths.downsample2_hidden},
        {"downsample2_out", kRagt2Widths.downsample2_out},
        {"width", kRagt2Widths.width},
        {"ffn_dim", kRagt2Widths.ffn_dim}}},
      {Architecture::kRast, {{"ffn_dim", kRastFfnDim}}},
      {Architecture::kRara,
       {{"attention_hidden", kRaraWidths.attention_hidden},
        {"sppf_pooled", kRaraWidths.sppf_pooled},
        {"sppf_fuse_kernel", kRaraWidths.sppf_fuse_kernel}}},
  };
  return defaults.at(a);
}

int stride_of(Architecture a) { return a == Architecture::kRagt2 || a == Architecture::kRagt3 ? 32 : 16; }

ImageSize grid_size(const ModelConfig& model) {
  const int stride = stride_of(model.architecture);
  return {model.input_size.width / stride, model.input_size.height / stride};
}

std::string input_size_name(ImageSize size) { return size.square() ? std::to_string(size.width) : to_string(size); }

std::optional<ImageSize> parse_input_size(const std::string& text) {
  const auto side = [](std::string_view t) -> std::optional<int> {
    int v = 0;
    const auto [end, error] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (error != std::errc() || end != t.data() + t.size() || t.empty()) return std::nullopt;
    return v;
  };
  const std::string_view t = text;
  const std::size_t x = t.find_first_of("xX");
  if (x == std::string_view::npos) {
    const auto s = side(t);
    if (!s) return std::nullopt;
    return square_input(*s);
  }
  const auto w = side(t.substr(0, x)), h = side(t.substr(x + 1));
  if (!w || !h) return std::nullopt;
  return ImageSize{*w, *h};
}

}  // namespace ragrasp
