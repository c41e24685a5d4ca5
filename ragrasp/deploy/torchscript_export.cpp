#include "ragrasp/deploy/torchscript_export.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include <torch/csrc/jit/frontend/tracer.h>
#include <torch/csrc/jit/passes/subgraph_rewrite.h>
#include <torch/csrc/jit/serialization/import.h>

#include "ragrasp/core/files.h"
#include "ragrasp/core/image_size_json.h"
#include "ragrasp/deploy/int8_quantization.h"
#include "ragrasp/deploy/torchscript_nms.h"
#include "ragrasp/deploy/tracing_guard.h"
#include "ragrasp/io/checkpoint.h"
#include "ragrasp/io/weights.h"
#include "ragrasp/ram/flip_average.h"
#include "ragrasp/ram/registry.h"

namespace ragrasp {

namespace fs = std::filesystem;

namespace {

// "ragrasp::models::ConvLayerImpl" -> "ConvLayer": a class name for the mirror's TorchScript type.
std::string class_name_of(const torch::nn::Module& m) {
  std::string name = m.name();
  if (const auto colon = name.rfind("::"); colon != std::string::npos) name = name.substr(colon + 2);
  if (name.size() > 4 && name.compare(name.size() - 4, 4, "Impl") == 0) name.resize(name.size() - 4);
  std::string out;
  for (char c : name) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  return out.empty() ? "Module" : out;
}

// A jit::Module with the same tree as `m`, holding m's own tensors (shared, not copied) under their names.
torch::jit::Module mirror_of(const torch::nn::Module& m, const std::shared_ptr<torch::jit::CompilationUnit>& cu) {
  torch::jit::Module out(c10::QualifiedName("__torch__.ragrasp." + class_name_of(m)), cu, /*shouldMangle=*/true);
  for (const auto& p : m.named_parameters(/*recurse=*/false)) out.register_parameter(p.key(), p.value(), false);
  for (const auto& b : m.named_buffers(/*recurse=*/false)) out.register_buffer(b.key(), b.value());
  for (const auto& c : m.named_children()) out.register_module(c.key(), mirror_of(*c.value(), cu));
  out.register_attribute("training", c10::BoolType::get(), false);
  return out;
}

}  // namespace

torch::jit::Module trace_grasp_net(models::GraspNet& net, const AnchorConfig& anchors, bool decode) {
  torch::NoGradGuard no_grad;
  const TracingGuard tracing(*net);  // until the traced module is built
  auto cu = std::make_shared<torch::jit::CompilationUnit>();
  torch::jit::Module self = mirror_of(*net, cu);
  const torch::Device device = net->parameters().front().device();
  const auto dtype = net->parameters().front().scalar_type();
  const auto input = torch::zeros({1, 3, anchors.input_size.height, anchors.input_size.width},
                                  torch::TensorOptions().device(device).dtype(dtype));
  const std::shared_ptr<torch::jit::Graph> graph =
      torch::jit::tracer::trace(
          {input},
          [&](torch::jit::Stack in) -> torch::jit::Stack {
            const torch::Tensor raw = net->forward(in[0].toTensor());
            return {decode ? ragrasp::decode(raw, anchors) : raw};
          },
          [](const torch::autograd::Variable&) { return std::string(); }, /*strict=*/true,
          /*force_outplace=*/false, &self, {"images"})
          .first->graph;
  auto* fn = cu->create_function(c10::QualifiedName(*self.type()->name(), "forward"), graph);
  self.type()->addMethod(fn);
  self.eval();
  return self;
}

torch::jit::Module traced_function(const std::string& name, const std::string& input_name, const torch::Tensor& example,
                                   const std::function<torch::Tensor(const torch::Tensor&)>& fn) {
  torch::NoGradGuard no_grad;
  auto cu = std::make_shared<torch::jit::CompilationUnit>();
  torch::jit::Module m(c10::QualifiedName("__torch__.ragrasp." + name), cu, /*shouldMangle=*/true);
  m.register_attribute("training", c10::BoolType::get(), false);
  const std::shared_ptr<torch::jit::Graph> graph =
      torch::jit::tracer::trace(
          {example}, [&](torch::jit::Stack in) -> torch::jit::Stack { return {fn(in[0].toTensor())}; },
          [](const torch::autograd::Variable&) { return std::string(); }, /*strict=*/true,
          /*force_outplace=*/false, &m, {input_name})
          .first->graph;
  m.type()->addMethod(cu->create_function(c10::QualifiedName(*m.type()->name(), "forward"), graph));
  return m;
}

torch::jit::Module with_flip_averaging(const torch::jit::Module& raw_net, const AnchorConfig& anchors) {
  const int k = anchors.anchors;
  // Traced at a batch of 2 (8 views), so that no size the tracer reads is the batch's.
  torch::jit::Module views = traced_function(
      "FlipViews", "images", torch::zeros({2, 3, anchors.input_size.height, anchors.input_size.width}), flip_views);
  torch::jit::Module average = traced_function(
      "FlipAverage", "raw", torch::zeros({8, kFieldsPerAnchor * k, anchors.grid_height(), anchors.grid_width()}),
      [k](const torch::Tensor& raw) { return average_flip_views(raw, k); });
  torch::jit::Module m("__torch__.ragrasp.FlipAveragingGraspNet");
  m.register_module("net", raw_net);
  m.register_module("views", views);
  m.register_module("average", average);
  m.register_attribute("training", c10::BoolType::get(), false);
  m.define(R"(
def forward(self, images):
    return self.average.forward(self.net.forward(self.views.forward(images)))
)");
  m.eval();
  return m;
}

torch::jit::Module with_decoding(const torch::jit::Module& raw_net, const AnchorConfig& anchors) {
  torch::jit::Module decoder = traced_function(
      "GraspDecoder", "raw",
      torch::zeros({1, kFieldsPerAnchor * anchors.anchors, anchors.grid_height(), anchors.grid_width()}),
      [&anchors](const torch::Tensor& raw) { return decode(raw, anchors); });
  torch::jit::Module m("__torch__.ragrasp.DecodingGraspNet");
  m.register_module("net", raw_net);
  m.register_module("decoder", decoder);
  m.register_attribute("training", c10::BoolType::get(), false);
  m.define(R"(
def forward(self, images):
    return self.decoder.forward(self.net.forward(images))
)");
  m.eval();
  return m;
}

void rewrite_silu(const std::shared_ptr<torch::jit::Graph>& graph) {
  torch::jit::SubgraphRewriter rewriter;
  rewriter.RegisterRewritePattern(R"IR(
graph(%x):
  %y = aten::silu(%x)
  return (%y))IR",
                                  R"IR(
graph(%x):
  %s = aten::sigmoid(%x)
  %y = aten::mul(%x, %s)
  return (%y))IR");
  auto g = graph;
  rewriter.runOnGraph(g);
}

torch::jit::Module freeze_grasp_module(const torch::jit::Module& traced) {
  torch::jit::Module m = traced.clone();
  m.eval();
  torch::jit::Module frozen = torch::jit::freeze(m);
  rewrite_silu(frozen.get_method("forward").graph());
  return frozen;
}

std::string archive_info_json(const ArchiveInfo& info) {
  const nlohmann::ordered_json j = {
      {"format", "ragrasp TorchScript archive 1"},
      {"model", info.model},
      {"input_size", info.input_size},
      {"anchors", info.anchors},
      {"stride", info.stride},
      {"anchor_w", info.anchor_w},
      {"anchor_h", info.anchor_h},
      {"decoded", info.decoded},
      {"frozen", info.frozen},
      {"weights", info.weights},
      {"precision", name_of(info.precision)},
      {"calibration", info.calibration},
      {"int8_key", info.int8_key},
      {"flip_average", info.flip_average},
      {"selection", info.selection ? nlohmann::ordered_json{{"max_grasps", info.selection->max_grasps},
                                                            {"min_confidence", info.selection->min_confidence},
                                                            {"nms_iou", info.selection->iou},
                                                            {"nms_angle_deg", info.selection->angle_deg}}
                                   : nlohmann::ordered_json()},
      {"input", fmt::format("[N, 3, {}, {}] float32 RGB in [0, 1], letterboxed (pad bottom/right, area resize)",
                            info.input_size.height, info.input_size.width)},
      {"output", info.selection ? "[N, max_grasps, 6]: each image's grasps after NMS, most confident first: "
                                  "confidence, cx, cy, w, h, theta_deg in [0, 180) (model-input pixels); rows of "
                                  "zeros after the last"
                 : info.decoded ? "[N, Hg*Wg*k, 6]: confidence, cx, cy, w, h, theta_deg (model-input pixels)"
                                : "[N, 6k, Hg, Wg] raw logits; channel a*6+f, f = conf, tx, ty, tw, th, ttheta"}};
  return j.dump(1) + "\n";
}

double max_relative_difference(const torch::Tensor& got, const torch::Tensor& want) {
  return ((got - want).abs() / want.abs().clamp_min(1.0)).max().item<double>();
}

ArchiveInfo parse_archive_info(const std::string& json, const std::string& path) {
  ArchiveInfo info;
  try {
    const auto j = nlohmann::json::parse(json);
    info.model = j.at("model").get<std::string>();
    info.input_size = j.at("input_size").get<ImageSize>();
    info.anchors = j.at("anchors").get<int>();
    info.stride = j.at("stride").get<int>();
    info.anchor_w = j.at("anchor_w").get<double>();
    info.anchor_h = j.at("anchor_h").get<double>();
    info.decoded = j.at("decoded").get<bool>();
    info.frozen = j.value("frozen", false);
    info.weights = j.value("weights", "");
    info.precision = parse_choice<Precision>(j.value("precision", name_of(Precision::kFloat32)), "precision");
    info.calibration = j.value("calibration", "");
    info.int8_key = j.value("int8_key", "");
    info.flip_average = j.value("flip_average", false);
    if (j.contains("selection") && !j["selection"].is_null()) {
      const auto& sel = j["selection"];
      NmsOptions nms;
      nms.max_grasps = sel.at("max_grasps").get<int>();
      nms.min_confidence = sel.at("min_confidence").get<double>();
      nms.iou = sel.at("nms_iou").get<double>();
      nms.angle_deg = sel.at("nms_angle_deg").get<double>();
      info.selection = nms;
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(fmt::format("{}: unreadable {} ({})", path, kArchiveInfoFile, e.what()));
  } catch (const std::invalid_argument& e) {  // a precision without a name
    throw std::runtime_error(fmt::format("{}: unreadable {} ({})", path, kArchiveInfoFile, e.what()));
  }
  return info;
}

void save_archive(const torch::jit::Module& module, const ArchiveInfo& info, const std::string& path) {
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(folder))
    throw std::runtime_error(fmt::format("{}: cannot write: no such folder {}", path, folder.string()));
  if (access(folder.c_str(), W_OK) != 0)
    throw std::runtime_error(fmt::format("{}: cannot write into {} ({})", path, folder.string(), std::strerror(errno)));
  if (fs::is_directory(target)) throw std::runtime_error(fmt::format("{}: is a folder", path));
  // Serialised in memory first: LibTorch's zip writer aborts the process when the disk fills under it.
  std::ostringstream bytes;
  module.save(bytes, {{kArchiveInfoFile, archive_info_json(info)}});
  write_file_atomically(path, bytes.str());
}

torch::jit::Module load_archive(const std::string& path, ArchiveInfo* info, std::optional<torch::Device> device) {
  if (!fs::is_regular_file(path)) throw std::runtime_error(fmt::format("{}: no such archive", path));
  torch::jit::ExtraFilesMap extra{{kArchiveInfoFile, ""}};
  torch::jit::Module m;
  try {
    m = device ? torch::jit::load(path, *device, extra) : torch::jit::load(path, c10::nullopt, extra);
  } catch (const c10::Error& e) {
    throw std::runtime_error(fmt::format("{}: not a TorchScript archive ({})", path, e.what_without_backtrace()));
  }
  if (info) *info = extra[kArchiveInfoFile].empty() ? ArchiveInfo{} : parse_archive_info(extra[kArchiveInfoFile], path);
  return m;
}

ArchiveInfo archive_info_of(const std::string& model, const AnchorConfig& anchors) {
  ArchiveInfo info;
  info.model = model;
  info.input_size = anchors.input_size;
  info.anchors = anchors.anchors;
  info.stride = anchors.stride;
  info.anchor_w = anchors.anchor_w;
  info.anchor_h = anchors.anchor_h;
  return info;
}

ArchiveInfo export_archive(const Config& config, const std::string& weights, const std::string& out,
                           const ExportOptions& options, bool* calibration_kept) {
  if (!fs::is_regular_file(weights)) throw std::runtime_error(fmt::format("{}: no such weights file", weights));
  const bool int8 = options.precision == Precision::kInt8;
  if (options.precision != Precision::kFloat32 && !int8)
    throw std::invalid_argument(fmt::format("export writes fp32 or int8 archives, not {}", name_of(options.precision)));
  models::GraspNet net = build_model(config.model);
  load_weights(net, weights, config.model.name);
  net->eval();
  const AnchorConfig anchors = anchors_of_weights(config.model, weights);
  const bool decode = options.decode || options.selection.has_value();
  ArchiveInfo info = archive_info_of(config.model.name, anchors);
  torch::jit::Module traced;
  // Decoding is traced with the network unless something comes between the two (flips) or the network is
  // not traced here (int8).
  const bool decode_apart = decode && (int8 || options.flip_average);
  if (int8) {
    traced = calibrated_int8(config.model, net, anchors, options.calibration, calibration_kept);
    info.int8_key = int8_key(net, options.calibration.images);
    info.calibration = options.calibration.source;
    info.precision = Precision::kInt8;
  } else {
    traced = trace_grasp_net(net, anchors, decode && !decode_apart);
    if (options.freeze) traced = freeze_grasp_module(traced);
  }
  if (options.flip_average) traced = with_flip_averaging(traced, anchors);
  if (decode_apart) traced = with_decoding(traced, anchors);
  if (options.selection) traced = with_grasp_selection(traced, *options.selection);
  info.flip_average = options.flip_average;
  info.decoded = decode;
  info.frozen = options.freeze || int8;
  info.selection = options.selection;
  info.weights = weights;
  save_archive(traced, info, out);
  return info;
}

}  // namespace ragrasp
