#include "ragrasp/analysis/model_info.h"

#include "ragrasp/deploy/tracing_guard.h"

#include <torch/csrc/jit/frontend/tracer.h>

namespace ragrasp {

namespace {

std::vector<int64_t> shape_of(const torch::jit::Value* v) {
  auto type = v->type()->cast<c10::TensorType>();
  if (!type) return {};
  auto sizes = type->sizes().concrete_sizes();
  return sizes ? *sizes : std::vector<int64_t>{};
}

int64_t numel(const std::vector<int64_t>& s) {
  int64_t n = 1;
  for (auto d : s) n *= d;
  return s.empty() ? 0 : n;
}

// A parameter of the unused template layer (`...transformer_encoder_layer.*`).
bool is_template_parameter(const std::string& name) {
  return name.find("transformer_encoder_layer.") != std::string::npos;
}

}  // namespace

MacCount count_macs(models::GraspNet& net, ImageSize input_size) {
  torch::NoGradGuard no_grad;
  std::shared_ptr<torch::jit::Graph> graph;
  {
    const TracingGuard tracing(*net);
    auto input = torch::zeros({1, 3, input_size.height, input_size.width});
    graph = torch::jit::tracer::trace(
                {input}, [&](torch::jit::Stack in) -> torch::jit::Stack { return {net->forward(in[0].toTensor())}; },
                [](const torch::autograd::Variable&) { return std::string(); }, /*strict=*/false)
                .first->graph;
  }

  MacCount macs;
  for (const auto* node : graph->nodes()) {
    const std::string kind = node->kind().toQualString();
    if (kind == "aten::_convolution" || kind == "aten::conv2d" || kind == "aten::conv_transpose2d") {
      const auto out = shape_of(node->output()), weight = shape_of(node->input(1));
      if (out.empty() || weight.size() != 4) continue;
      bool transposed = kind == "aten::conv_transpose2d";
      if (kind == "aten::_convolution") transposed = torch::jit::toIValue(node->input(6))->toBool();
      // A transposed conv's weight is [Cin, Cout/groups, kh, kw]: each input element feeds Cout/g*kh*kw.
      macs.conv += transposed ? numel(shape_of(node->input(0))) * weight[1] * weight[2] * weight[3]
                              : numel(out) * weight[1] * weight[2] * weight[3];
    } else if (kind == "aten::linear") {
      const auto out = shape_of(node->output()), weight = shape_of(node->input(1));
      if (!out.empty() && weight.size() == 2) macs.linear += numel(out) * weight[1];
    } else if (kind == "aten::matmul" || kind == "aten::bmm") {
      // A linear layer on a 3-D input is traced as a matmul with the (transposed) 2-D weight.
      const auto a = shape_of(node->input(0)), b = shape_of(node->input(1)), out = shape_of(node->output());
      if (a.empty() || out.empty()) continue;
      (b.size() == 2 ? macs.linear : macs.attention) += numel(out) * a.back();
    }
  }
  return macs;
}

ModelInfo describe_model(const ModelConfig& config, models::GraspNet& net) {
  ModelInfo info;
  info.model = config.name;
  for (const auto& p : net->named_parameters()) {
    info.parameters += p.value().numel();
    if (!is_template_parameter(p.key())) info.parameters_used += p.value().numel();
  }
  info.macs = count_macs(net, config.input_size);
  info.grid = grid_size(config);
  info.anchors = config.anchors;
  info.input_size = config.input_size;
  return info;
}

}  // namespace ragrasp
