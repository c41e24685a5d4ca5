#include "ragrasp/io/checkpoint.h"

#include <fmt/format.h>

#include <cstring>
#include <filesystem>
#include <sstream>

#include "ragrasp/core/files.h"

namespace ragrasp {

namespace {

// Format 2 adds a checksum of each set of weights, format 3 the input height (input_size is the width); files of
// format 1 (without checksums) and 2 (square inputs) still load.
constexpr int64_t kFormatVersion = 3;
const char* kFormatKey = "ragrasp_checkpoint_format";
// The raw weights that training continues from, when "weights" holds their moving average.
const char* kTrainingWeightsKey = "training_weights";

std::string checksum_key(const char* weights_key) { return std::string(weights_key) + "_checksum"; }

// FNV-1a over 64-bit words (and the odd tail bytes) of `bytes`, continuing from `h`.
std::uint64_t mix(std::uint64_t h, const void* bytes, std::size_t n) {
  constexpr std::uint64_t kPrime = 0x100000001b3ULL;
  const auto* p = static_cast<const unsigned char*>(bytes);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    std::uint64_t word;
    std::memcpy(&word, p + i, 8);
    h = (h ^ word) * kPrime;
  }
  for (; i < n; ++i) h = (h ^ p[i]) * kPrime;
  return h;
}

// A checksum of every parameter and buffer of `net`: names, types, shapes and values, in registration order.
int64_t weights_checksum(models::GraspNet& net) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  const auto add = [&](const std::string& name, const torch::Tensor& t) {
    const torch::Tensor values = t.detach().to(torch::kCPU).contiguous();
    h = mix(h, name.data(), name.size());
    const auto type = static_cast<int64_t>(values.scalar_type());
    h = mix(h, &type, sizeof type);
    h = mix(h, values.sizes().data(), values.sizes().size() * sizeof(int64_t));
    h = mix(h, values.data_ptr(), values.numel() * values.element_size());
  };
  for (const auto& p : net->named_parameters()) add(p.key(), p.value());
  for (const auto& b : net->named_buffers()) add(b.key(), b.value());
  return static_cast<int64_t>(h);
}

torch::serialize::InputArchive open_archive(const std::string& path) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path);
  } catch (const c10::Error& e) {
    throw std::runtime_error(fmt::format("{}: not a readable ragrasp checkpoint (truncated or another format): {}",
                                         path, e.what_without_backtrace()));
  }
  return archive;
}

template <typename T>
T read_value(torch::serialize::InputArchive& archive, const std::string& path, const std::string& key) {
  c10::IValue value;
  if (!archive.try_read(key, value))
    throw std::runtime_error(fmt::format("{}: ragrasp checkpoint without '{}'", path, key));
  try {
    return value.to<T>();
  } catch (const c10::Error&) {
    // IValue::to throws a bare c10::Error that names neither the file nor the key.
    throw std::runtime_error(fmt::format("{}: ragrasp checkpoint whose '{}' is of type {}, not {}", path, key,
                                         value.type()->str(), c10::getTypePtr<T>()->str()));
  }
}

CheckpointMeta read_meta(torch::serialize::InputArchive& archive, const std::string& path) {
  c10::IValue format;
  if (!archive.try_read(kFormatKey, format))
    throw std::runtime_error(fmt::format("{}: a LibTorch archive, but not a ragrasp checkpoint", path));
  if (!format.isInt())
    throw std::runtime_error(fmt::format("{}: ragrasp checkpoint whose '{}' is of type {}, not int", path, kFormatKey,
                                         format.type()->str()));
  if (format.toInt() > kFormatVersion)
    throw std::runtime_error(
        fmt::format("{}: checkpoint format {} is newer than this ragrasp ({})", path, format.toInt(), kFormatVersion));
  CheckpointMeta m;
  m.format = format.toInt();
  m.model = read_value<std::string>(archive, path, "model");
  m.architecture = read_value<std::string>(archive, path, "architecture");
  m.anchors = static_cast<int>(read_value<int64_t>(archive, path, "anchors"));
  m.input_size.width = static_cast<int>(read_value<int64_t>(archive, path, "input_size"));
  m.input_size.height =
      m.format >= 3 ? static_cast<int>(read_value<int64_t>(archive, path, "input_height")) : m.input_size.width;
  m.anchor_w = read_value<double>(archive, path, "anchor_w");
  m.anchor_h = read_value<double>(archive, path, "anchor_h");
  m.epoch = static_cast<int>(read_value<int64_t>(archive, path, "epoch"));
  m.best_accuracy = read_value<double>(archive, path, "best_accuracy");
  m.config_yaml = read_value<std::string>(archive, path, "config_yaml");
  return m;
}

}  // namespace

CheckpointMeta checkpoint_meta_of(const Config& config) {
  CheckpointMeta m;
  m.model = config.model.name;
  m.architecture = name_of(config.model.architecture);
  m.anchors = config.model.anchors;
  m.input_size = config.model.input_size;
  m.anchor_w = config.model.anchor_w;
  m.anchor_h = config.model.anchor_h;
  m.config_yaml = config_to_yaml(config, "The resolved config of the run: every key, as it was used.");
  return m;
}

bool is_ragrasp_checkpoint(const std::string& path) {
  // Both LibTorch archives and Python zip checkpoints are zip files; only ours holds the format key.
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(path);
    c10::IValue format;
    return archive.try_read(kFormatKey, format);
  } catch (const c10::Error&) {
    return false;
  }
}

void save_checkpoint(const std::string& path, models::GraspNet& net, torch::optim::Optimizer* optimizer,
                     const CheckpointMeta& meta, models::GraspNet* training) {
  torch::serialize::OutputArchive archive;
  archive.write(kFormatKey, c10::IValue(kFormatVersion));
  archive.write("model", c10::IValue(meta.model));
  archive.write("architecture", c10::IValue(meta.architecture));
  archive.write("anchors", c10::IValue(static_cast<int64_t>(meta.anchors)));
  archive.write("input_size", c10::IValue(static_cast<int64_t>(meta.input_size.width)));
  archive.write("input_height", c10::IValue(static_cast<int64_t>(meta.input_size.height)));
  archive.write("anchor_w", c10::IValue(meta.anchor_w));
  archive.write("anchor_h", c10::IValue(meta.anchor_h));
  archive.write("epoch", c10::IValue(static_cast<int64_t>(meta.epoch)));
  archive.write("best_accuracy", c10::IValue(meta.best_accuracy));
  archive.write("config_yaml", c10::IValue(meta.config_yaml));
  torch::serialize::OutputArchive weights;
  net->save(weights);
  archive.write("weights", weights);
  archive.write(checksum_key("weights"), c10::IValue(weights_checksum(net)));
  if (training) {
    torch::serialize::OutputArchive raw;
    (*training)->save(raw);
    archive.write(kTrainingWeightsKey, raw);
    archive.write(checksum_key(kTrainingWeightsKey), c10::IValue(weights_checksum(*training)));
  }
  if (optimizer) {
    torch::serialize::OutputArchive state;
    optimizer->save(state);
    archive.write("optimizer", state);
  }
  // Serialised in memory first: LibTorch's zip writer aborts the process when the disk fills under it.
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomically(path, bytes.str());
}

CheckpointMeta read_checkpoint_meta(const std::string& path) {
  auto archive = open_archive(path);
  return read_meta(archive, path);
}

Config checkpoint_config(const std::string& path) {
  const std::filesystem::path beside = std::filesystem::path(path).parent_path() / "config.yaml";
  if (std::filesystem::is_regular_file(beside)) return load_config(beside.string());
  return config_from_yaml(read_checkpoint_meta(path).config_yaml, path);
}

AnchorConfig anchors_of_weights(const ModelConfig& model, const std::string& weights) {
  AnchorConfig a = anchor_config_of(model);
  if (!weights.empty() && is_ragrasp_checkpoint(weights)) {
    const CheckpointMeta meta = read_checkpoint_meta(weights);
    if (meta.anchor_w > 0 && meta.anchor_h > 0) a.anchor_w = meta.anchor_w, a.anchor_h = meta.anchor_h;
  }
  return a;
}

CheckpointMeta load_checkpoint(const std::string& path, models::GraspNet& net, torch::optim::Optimizer* optimizer,
                               const std::string& expected_model, models::GraspNet* training) {
  auto archive = open_archive(path);
  const CheckpointMeta meta = read_meta(archive, path);
  if (!expected_model.empty() && meta.model != expected_model)
    throw std::runtime_error(
        fmt::format("{}: a checkpoint of {}, not of {} (the config's model)", path, meta.model, expected_model));
  try {
    // Module::load replaces tensors whatever their shape: compare the shapes before and after.
    auto load_into = [&](models::GraspNet& into, const char* key) {
      torch::serialize::InputArchive weights;
      if (!archive.try_read(key, weights))
        throw std::runtime_error(fmt::format(
            "{}: no '{}' in the checkpoint{}", path, key,
            std::strcmp(key, kTrainingWeightsKey) == 0
                ? ": only a run's last.ckpt keeps the raw weights, and only when train.ema_decay averages them"
                : ""));
      std::vector<std::pair<std::string, std::vector<int64_t>>> shapes;
      for (const auto& p : into->named_parameters()) shapes.emplace_back(p.key(), p.value().sizes().vec());
      into->load(weights);
      auto after = into->named_parameters();
      for (const auto& [name, shape] : shapes)
        if (after[name].sizes().vec() != shape)
          throw std::runtime_error(fmt::format("{}: '{}' has another shape than in {}", path, name, expected_model));
      c10::IValue stored;
      const bool has_checksum = archive.try_read(checksum_key(key), stored);
      if (has_checksum && !stored.isInt())
        throw std::runtime_error(fmt::format("{}: ragrasp checkpoint whose '{}' is of type {}, not int", path,
                                             checksum_key(key), stored.type()->str()));
      if (!has_checksum && meta.format >= 2)
        throw std::runtime_error(fmt::format("{}: no checksum of its '{}'", path, key));
      if (has_checksum && stored.toInt() != weights_checksum(into))
        throw std::runtime_error(fmt::format(
            "{}: the '{}' do not match their checksum: the file is damaged (a disk or copy error)", path, key));
    };
    load_into(net, "weights");
    if (training) load_into(*training, kTrainingWeightsKey);
    if (optimizer) {
      // A run resumes with its AdamW moments; a checkpoint without them (a best.ckpt) would restart them silently.
      torch::serialize::InputArchive state;
      if (!archive.try_read("optimizer", state))
        throw std::runtime_error(fmt::format(
            "{}: holds no optimiser state (best.ckpt keeps the weights only): a run resumes from its last.ckpt", path));
      optimizer->load(state);
    }
  } catch (const c10::Error& e) {
    throw std::runtime_error(
        fmt::format("{}: the weights do not fit {}: {}", path, expected_model, e.what_without_backtrace()));
  }
  return meta;
}

}  // namespace ragrasp
